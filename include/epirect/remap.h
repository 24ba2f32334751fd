/* epirect — remap module (in progress). */
#ifndef EPIRECT_REMAP_H
#define EPIRECT_REMAP_H
#include "epirect/status.h"
#endif
