/* Known-answer vectors for the lens models. Two kinds: values computed
 * independently (plain Python from the formulas, equal to OpenCV 4.6's
 * projectPoints to 2e-16), checked to 1e-15; and a golden FNV-1a hash of
 * the exact bits of every result (distort, undistort, valid field, on a
 * grid of points for each model), which must be the same on every target:
 * the lens arithmetic is +, -, *, /, sqrt and the library's own atan/tan,
 * without FMA contraction. Self-contained: public API, stdio, string and
 * math only. */
#include "kat_lens.h"
#include <math.h>
#include <stdint.h>
#include <string.h>
#include "epirect/lens.h"

typedef struct kat_lens_case {
    epr_lens_model model;
    int n;
    double k[8];
    double x, y, xd, yd;   /* Python / cv2 */
} kat_lens_case;

static const kat_lens_case kat_cases[] = {
    {EPR_LENS_BROWN, 5, {-0.28, 0.07, 0.0012, -0.0008, -0.01, 0, 0, 0},
     -0.7, 0.45, -0.58753760732812499, 0.37817760471093753},
    {EPR_LENS_RATIONAL, 8, {0.3, -0.12, 0.0005, 0.0011, 0.02, 0.55, -0.09, 0.04},
     1.0, 0.8, 0.68955941711073032, 0.55102433368858428},
    {EPR_LENS_FISHEYE, 4, {-0.013, 0.0021, -0.0005, 0.0001, 0, 0, 0, 0},
     1.1, 0.8, 0.75001450850626217, 0.54546509709546331},
};

/* Golden hash of the bits of every result below (host = Cortex-M4). */
static const uint64_t kat_lens_golden = 0x55bc1b8e149c24e9ULL;

static uint64_t fnv(uint64_t h, double v)
{
    uint64_t b;
    int i;
    memcpy(&b, &v, sizeof b);
    for (i = 0; i < 8; i++) {
        h ^= (b >> (8 * i)) & 0xffu;
        h *= 0x100000001b3ULL;
    }
    return h;
}

/* Distort and undistort on a 9 x 9 grid over 0.8 of the valid field (and
 * at most 1.2); fold the bits of every output into h. */
static int grid(FILE *log, const epr_lens *L, uint64_t *h)
{
    double lim = L->r_valid < 1.5 ? 0.8 * L->r_valid / sqrt(2.0) : 1.2 / sqrt(2.0);
    int i, j, fails = 0;
    for (i = 0; i < 9; i++)
        for (j = 0; j < 9; j++) {
            double x = lim * (i - 4) / 4.0, y = lim * (j - 4) / 4.0, xd, yd, ux, uy;
            int it = 0;
            if (epr_lens_distort(L, x, y, &xd, &yd) != EPR_OK ||
                epr_lens_undistort(L, xd, yd, &ux, &uy, &it) != EPR_OK) {
                if (log) fprintf(log, "kat_lens: model %d grid (%d, %d) refused\n", (int)L->model, i, j);
                fails++;
                continue;
            }
            *h = fnv(fnv(fnv(fnv(fnv(*h, xd), yd), ux), uy), (double)it);
        }
    return fails;
}

int kat_lens(FILE *log)
{
    uint64_t h = 0xcbf29ce484222325ULL;
    size_t c;
    int fails = 0;
    for (c = 0; c < sizeof kat_cases / sizeof kat_cases[0]; c++) {
        const kat_lens_case *k = &kat_cases[c];
        epr_lens L;
        double xd, yd;
        if (epr_lens_init(k->model, k->k, k->n, &L) != EPR_OK ||
            epr_lens_distort(&L, k->x, k->y, &xd, &yd) != EPR_OK) {
            if (log) fprintf(log, "kat_lens: case %d refused\n", (int)c);
            fails++;
            continue;
        }
        if (!(fabs(xd - k->xd) <= 1e-15 && fabs(yd - k->yd) <= 1e-15)) {
            if (log) fprintf(log, "kat_lens: case %d distort (%.17g, %.17g), expected (%.17g, %.17g)\n",
                             (int)c, xd, yd, k->xd, k->yd);
            fails++;
        }
        h = fnv(fnv(h, L.r_valid), L.rd_valid);
        fails += grid(log, &L, &h);
    }
    if (h != kat_lens_golden) {
        if (log) fprintf(log, "kat_lens: result bits hash 0x%016llx, golden 0x%016llx\n",
                         (unsigned long long)h, (unsigned long long)kat_lens_golden);
        fails++;
    }
    return fails;
}
