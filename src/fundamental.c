/* fundamental: in progress. */
#include "epirect/fundamental.h"
typedef int epr_fundamental_placeholder;
