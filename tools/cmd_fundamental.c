/* epirect fundamental (in progress). */
#include "cli.h"
int cmd_fundamental(int argc, char **argv)
{
    (void)argc; (void)argv;
    cli_error("fundamental", "not implemented yet");
    return CLI_FAILED;
}
