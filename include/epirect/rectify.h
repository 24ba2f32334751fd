/* epirect — rectify module (in progress). */
#ifndef EPIRECT_RECTIFY_H
#define EPIRECT_RECTIFY_H
#include "epirect/status.h"
#endif
