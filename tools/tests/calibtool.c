/* Test helper for the calibration reader (tools/calib_io.c):
 *   calibtool print FILE...        merged values, one key per line (%.17g)
 *   calibtool fuzz SEED N FILE     N mutated copies of FILE (byte flips,
 *                                  insertions, deletions, truncations)
 *                                  through cli_calib_parse: every one must
 *                                  return, and every error must read
 *                                  "NAME:LINE: ..." with LINE >= 1.
 * Exit status 0 on success, 1 on a reader error (message on stderr), 2 on
 * a fuzz violation. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "calib_io.h"

static void print_vals(const char *k, const double *v, int n)
{
    int i;
    printf("%s", k);
    for (i = 0; i < n; i++) printf(" %.17g", v[i]);
    printf("\n");
}

static int cmd_print(int n, char **paths)
{
    cli_calib c;
    char err[512];
    int rc = cli_calib_load((const char *const *)paths, n, &c, err, sizeof err), i;
    if (rc != 0) {
        fprintf(stderr, "%s\n", err);
        return 1;
    }
    printf("have 0x%02x\n", c.have);
    if (c.width || c.height) printf("size %d %d\n", c.width, c.height);
    for (i = 0; i < 2; i++) {
        char k[8];
        if (c.have & (i ? CLI_CALIB_M2 : CLI_CALIB_M1)) {
            snprintf(k, sizeof k, "M%d", i + 1);
            print_vals(k, c.K[i].m, 9);
        }
        if (c.have & (i ? CLI_CALIB_D2 : CLI_CALIB_D1)) {
            snprintf(k, sizeof k, "D%d", i + 1);
            printf("model%d %d\n", i + 1, (int)c.lens[i].model);
            print_vals(k, c.lens[i].k, c.nd[i]);
        }
    }
    if (c.have & CLI_CALIB_R) print_vals("R", c.R.m, 9);
    if (c.have & CLI_CALIB_T) print_vals("T", c.T.v, 3);
    return 0;
}

static uint64_t next(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

/* A few random edits of src (len) into dst (capacity cap); returns the length. */
static size_t mutate(uint64_t *s, const char *src, size_t len, char *dst, size_t cap)
{
    static const char pool[] = "%:-[]{},!\"'#\n \t0123456789.eE+-abcdMDRTx&*|>?@`\\";
    size_t n = len, i;
    int e, edits = 1 + (int)(next(s) % 4);
    memcpy(dst, src, len);
    for (e = 0; e < edits; e++) {
        size_t at = n ? (size_t)(next(s) % n) : 0;
        switch (next(s) % 4) {
        case 0: if (n) dst[at] = pool[next(s) % (sizeof pool - 1)]; break;
        case 1: if (n < cap) { for (i = n; i > at; i--) dst[i] = dst[i - 1]; dst[at] = pool[next(s) % (sizeof pool - 1)]; n++; } break;
        case 2: if (n) { for (i = at; i + 1 < n; i++) dst[i] = dst[i + 1]; n--; } break;
        default: n = at; break;
        }
    }
    return n;
}

static int cmd_fuzz(uint64_t seed, long count, const char *path)
{
    static char src[1 << 16], dst[(1 << 16) + 16];
    FILE *f = fopen(path, "rb");
    size_t len;
    long k, errors = 0;
    if (!f) return 1;
    len = fread(src, 1, sizeof src, f);
    fclose(f);
    for (k = 0; k < count; k++) {
        cli_calib c;
        char err[512];
        size_t n = mutate(&seed, src, len, dst, sizeof dst - 16);
        int rc;
        err[0] = '\0';
        cli_calib_init(&c);
        rc = cli_calib_parse(dst, n, "fuzz.yml", &c, err, sizeof err);
        if (rc == 0) rc = cli_calib_finish(&c, err, sizeof err);
        if (rc != 0) {
            int line = 0;
            if (sscanf(err, "fuzz.yml:%d:", &line) != 1 || line < 1) {
                fprintf(stderr, "fuzz case %ld: message without a line number: %s\n", k, err);
                return 2;
            }
            errors++;
        }
    }
    printf("fuzz: %ld cases, %ld refused with a line number, %ld accepted\n", count, errors, count - errors);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc >= 3 && strcmp(argv[1], "print") == 0) return cmd_print(argc - 2, argv + 2);
    if (argc == 5 && strcmp(argv[1], "fuzz") == 0)
        return cmd_fuzz(strtoull(argv[2], NULL, 10), strtol(argv[3], NULL, 10), argv[4]);
    fprintf(stderr, "usage: calibtool print FILE... | fuzz SEED N FILE\n");
    return 1;
}
