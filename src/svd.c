/* svd: in progress. */
#include "epirect/svd.h"
typedef int epr_svd_placeholder;
