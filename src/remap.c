/* remap: in progress. */
#include "epirect/remap.h"
typedef int epr_remap_placeholder;
