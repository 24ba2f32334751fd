/* epirect selftest (in progress). */
#include "cli.h"
int cmd_selftest(int argc, char **argv)
{
    (void)argc; (void)argv;
    cli_error("selftest", "not implemented yet");
    return CLI_FAILED;
}
