/* Known-answer checks for the rectify module (host and Cortex-M4). */
#ifndef EPR_KAT_RECTIFY_H
#define EPR_KAT_RECTIFY_H
#include <stdio.h>

/* Runs the checks, prints each failure to log; returns the number of failures. */
int kat_rectify(FILE *log);

#endif
