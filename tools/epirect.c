/* epirect CLI (in progress). */
#include <stdio.h>
#include "epirect/epirect.h"
int main(void) { printf("epirect %s\n", EPIRECT_VERSION_STRING); return 0; }
