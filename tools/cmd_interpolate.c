/* epirect interpolate (in progress). */
#include "cli.h"
int cmd_interpolate(int argc, char **argv)
{
    (void)argc; (void)argv;
    cli_error("interpolate", "not implemented yet");
    return CLI_FAILED;
}
