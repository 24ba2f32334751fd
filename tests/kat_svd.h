/* Known-answer checks for the Jacobi SVD and eigen-solver (host and Cortex-M4). */
#ifndef EPR_KAT_SVD_H
#define EPR_KAT_SVD_H
#include <stdio.h>

/* Runs the checks, prints each failure to log; returns the number of failures. */
int kat_svd(FILE *log);

#endif
