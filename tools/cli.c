/* CLI helpers (in progress: the CLI helper owns this file). */
#include "cli.h"
#include <stdarg.h>
void cli_error(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "epirect %s: ", cmd);
    va_start(ap, fmt); vfprintf(stderr, fmt, ap); va_end(ap);
    fputc('\n', stderr);
}
