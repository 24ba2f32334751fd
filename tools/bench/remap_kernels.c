/* Whole-frame remap speed of each SIMD interior kernel this CPU can run,
 * relative to the portable one, in one process (the kernel forced through
 * the library's internal test hook), on `epirect bench`'s homography
 * (1920x1080, 3 deg about (0.8, 0.6, 0.2), f = 1.2 w) and random pixels;
 * each kernel's output is checked against the portable one. Best of K
 * runs of thread CPU time (robust on a loaded machine). Benchmark only:
 *   cc -O2 -Iinclude tools/bench/remap_kernels.c -Lbuild -lepirect -lm \
 *      -Wl,-rpath,build -o /tmp/remap_kernels && /tmp/remap_kernels 9
 */
#define _POSIX_C_SOURCE 200809L
#include "epirect/remap.h"
#include "../../src/remap/remap_simd.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double cpu_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* H = K R K^-1, R = 3 deg about (0.8, 0.6, 0.2) */
static void bench_h(int w, int h, epr_mat3 *H)
{
    double f = 1.2 * w, cx = (w - 1) / 2.0, cy = (h - 1) / 2.0, n = sqrt(0.64 + 0.36 + 0.04);
    double x = 0.8 / n, y = 0.6 / n, z = 0.2 / n, th = 3.0 * 3.14159265358979323846 / 180.0;
    double c = cos(th), s = sin(th), t = 1 - c;
    double R[9] = {c + x * x * t, x * y * t - z * s, x * z * t + y * s, y * x * t + z * s, c + y * y * t,
                   y * z * t - x * s, z * x * t - y * s, z * y * t + x * s, c + z * z * t};
    double K[9] = {f, 0, cx, 0, f, cy, 0, 0, 1}, Ki[9] = {1 / f, 0, -cx / f, 0, 1 / f, -cy / f, 0, 0, 1}, T[9];
    int i, j, l;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            T[3 * i + j] = 0;
            for (l = 0; l < 3; l++) T[3 * i + j] += K[3 * i + l] * R[3 * l + j];
        }
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            H->m[3 * i + j] = 0;
            for (l = 0; l < 3; l++) H->m[3 * i + j] += T[3 * i + l] * Ki[3 * l + j];
        }
}

/* Best frame time of kernel k over runs, output in dst. */
static double best_time(epr_remap_plan *plan, int k, const unsigned char *src, unsigned char *dst, size_t row,
                        void *sc, size_t sb, int runs)
{
    double best = 1e30;
    int i;
    epr_rm_plan_set_kernel(plan, k);
    for (i = 0; i < runs; i++) {
        double t0 = cpu_s(), t;
        epr_remap_frame(plan, src, row, dst, row, sc, sb);
        t = cpu_s() - t0;
        if (t < best) best = t;
    }
    return best;
}

int main(int argc, char **argv)
{
    static const char *names[] = {"portable", "sse2", "avx2", "avx512", "neon"};
    const int W = 1920, H = 1080, runs = argc > 1 ? atoi(argv[1]) : 9;
    epr_mat3 Hm;
    int fmt, k;
    bench_h(W, H, &Hm);
    printf("{\"best_kernel\": \"%s\"", names[epr_rm_kernel_best()]);
    for (fmt = 0; fmt < 4; fmt++) {
        epr_remap_params p;
        epr_remap_plan *plan;
        size_t pb, sb, row, i;
        int bpp;
        void *pm, *sc;
        unsigned char *src, *ref, *dst;
        double t0;
        epr_remap_params_default(&p, W, H, W, H, (epr_remap_pixel_format)fmt);
        epr_remap_pixel_size(p.format, &bpp);
        row = (size_t)W * (size_t)bpp;
        if (epr_remap_plan_size(&p, &pb) != EPR_OK || !(pm = malloc(pb))) return 1;
        if (epr_remap_plan_init(&Hm, &p, pm, pb, &plan) != EPR_OK) return 1;
        if (epr_remap_scratch_size(plan, &sb) != EPR_OK || !(sc = malloc(sb))) return 1;
        src = malloc(row * H); ref = malloc(row * H); dst = malloc(row * H);
        if (!src || !ref || !dst) return 1;
        srand(1);
        for (i = 0; i < row * H; i++) src[i] = (unsigned char)rand();
        t0 = best_time(plan, EPR_RM_KERNEL_PORTABLE, src, ref, row, sc, sb, runs);
        printf(", \"%s\": {\"portable_mpix_per_s\": %.1f", fmt == 0 ? "gray8" : fmt == 1 ? "rgb8" : fmt == 2 ? "rgba8" : "gray16",
               W * H / t0 / 1e6);
        for (k = 1; k < EPR_RM_KERNEL_COUNT; k++) {
            double t;
            if (!epr_rm_kernel_available(k)) continue;
            t = best_time(plan, k, src, dst, row, sc, sb, runs);
            if (memcmp(ref, dst, row * H)) {
                fprintf(stderr, "remap_kernels: kernel %s differs from the portable one\n", names[k]);
                return 2;
            }
            printf(", \"%s\": %.2f", names[k], t0 / t);
        }
        printf("}");
        free(pm); free(sc); free(src); free(ref); free(dst);
    }
    printf("}\n");
    return 0;
}
