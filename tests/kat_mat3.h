/* Known-answer checks for mat3 (host and Cortex-M4). */
#ifndef EPR_KAT_MAT3_H
#define EPR_KAT_MAT3_H
#include <stdio.h>

/* Runs the checks, prints each failure to log; returns the number of failures. */
int kat_mat3(FILE *log);

#endif
