/* Known answers for the fundamental module (first part; more vectors follow). */
#include "kat_fundamental.h"
#include "epirect/fundamental.h"
#include <math.h>

int kat_fundamental(FILE *log)
{
    int fails = 0;
    epr_mat3 F = {{0, 0, 0, 0, 0, -1, 0, 1, 0}};
    epr_match m = {10.0, 20.0, 3.0, 23.0};
    double d = 0.0;
    if (epr_sampson_distance(&F, &m, &d) != EPR_OK || fabs(d - 2.1213203435596424) > 1e-12) {
        fprintf(log, "kat_fundamental: sampson %.17g\n", d);
        fails++;
    }
    return fails;
}
