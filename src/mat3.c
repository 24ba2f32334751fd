/* mat3: in progress. */
#include "epirect/mat3.h"
typedef int epr_mat3_placeholder;
