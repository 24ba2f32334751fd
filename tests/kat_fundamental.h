/* Known-answer checks for the fundamental module (host and Cortex-M4). */
#ifndef EPR_KAT_FUNDAMENTAL_H
#define EPR_KAT_FUNDAMENTAL_H
#include <stdio.h>

/* Runs the checks, prints each failure to log; returns the number of failures. */
int kat_fundamental(FILE *log);

#endif
