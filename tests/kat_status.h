/* Known-answer checks for status names and messages (host and Cortex-M4). */
#ifndef EPR_KAT_STATUS_H
#define EPR_KAT_STATUS_H
#include <stdio.h>

/* Runs the checks, prints each failure to log; returns the number of failures. */
int kat_status(FILE *log);

#endif
