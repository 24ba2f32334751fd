/* epirect rectify (in progress). */
#include "cli.h"
int cmd_rectify(int argc, char **argv)
{
    (void)argc; (void)argv;
    cli_error("rectify", "not implemented yet");
    return CLI_FAILED;
}
