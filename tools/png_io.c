/* PNG I/O (in progress). */
#include "cli.h"
typedef int png_io_placeholder;
