/* rotation: in progress. */
#include "epirect/rotation.h"
typedef int epr_rotation_placeholder;
