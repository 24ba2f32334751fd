/* min_rotation: in progress. */
#include "epirect/min_rotation.h"
typedef int epr_min_rotation_placeholder;
