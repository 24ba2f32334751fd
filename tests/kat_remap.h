/* Known-answer vectors of the remap module (golden CRC32s of warped
 * synthetic frames), for the host tests and the Cortex-M4 self-test. */
#ifndef EPR_KAT_REMAP_H
#define EPR_KAT_REMAP_H
#include <stdio.h>
/* Returns the number of failures; each is printed to log. */
int kat_remap(FILE *log);
#endif
