/* epirect rotate (in progress). */
#include "cli.h"
int cmd_rotate(int argc, char **argv)
{
    (void)argc; (void)argv;
    cli_error("rotate", "not implemented yet");
    return CLI_FAILED;
}
