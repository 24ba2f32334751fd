/* Known-answer vectors for the lens module (host and Cortex-M4 self-test). */
#ifndef EPR_KAT_LENS_H
#define EPR_KAT_LENS_H
#include <stdio.h>

/* Runs the vectors; returns the number of failures, each printed to log
 * (log may be NULL). */
int kat_lens(FILE *log);
#endif
