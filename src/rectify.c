/* rectify: in progress. */
#include "epirect/rectify.h"
typedef int epr_rectify_placeholder;
