/* Known-answer vectors for the min_rotation module (host and Cortex-M4 self-test). */
#ifndef EPR_KAT_MIN_ROTATION_H
#define EPR_KAT_MIN_ROTATION_H
#include <stdio.h>

/* Runs the vectors; returns the number of failures, each printed to log
 * (log may be NULL). */
int kat_min_rotation(FILE *log);
#endif
