/* epirect warp (in progress). */
#include "cli.h"
int cmd_warp(int argc, char **argv)
{
    (void)argc; (void)argv;
    cli_error("warp", "not implemented yet");
    return CLI_FAILED;
}
