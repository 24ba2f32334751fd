/* Fuzz target: the match-file parser (tools/cli.c, cli_read_matches and
 * cli_read_matches_in). The bytes are the file; the first two give an
 * image size for the bounded reader. Properties (a failure traps):
 *   - the same file read twice gives the same matches;
 *   - it is accepted exactly when a reference reader written from the
 *     documented format accepts it, with the same values bit for bit
 *     (files with lines over 4000 characters are left out of that
 *     comparison: the 4096 limit itself is finding 6 of issue 13);
 *   - every match is finite; the bounded reader gives the same list or
 *     refuses, and what it accepts lies in the image (+ 2 px margin);
 *   - a refusal has a one-line message. */
#define _POSIX_C_SOURCE 200809L
#include "fuzz_util.h"
#include "fuzz_file.h"
#include "cli.h"
#include <ctype.h>

#define REF_LINE_MAX 4000

/* One token: the documented character set, all of it a finite strtod. */
static int ref_number(const char *t, size_t len, double *v)
{
    char buf[128], *end;
    size_t i;
    if (len == 0 || len >= sizeof buf) return 0;
    for (i = 0; i < len; i++)
        if (!(isdigit((unsigned char)t[i]) || strchr("+-.eE", t[i]))) return 0;
    memcpy(buf, t, len);
    buf[len] = '\0';
    *v = strtod(buf, &end);
    return end == buf + len && isfinite(*v);
}

/* 1 ok (*added: 0 or 1 match into m), 0 bad line. */
static int ref_line(const char *s, size_t len, epr_match *m, int *added)
{
    double v[4];
    size_t i = 0;
    int n = 0;
    *added = 0;
    if (len > 0 && s[len - 1] == '\r') len--;
    if (memchr(s, '\0', len)) return 0;
    while (i < len && (s[i] == ' ' || s[i] == '\t')) i++;
    if (i == len || s[i] == '#') return 1;
    while (i < len) {
        size_t start = i;
        while (i < len && s[i] != ' ' && s[i] != '\t') i++;
        if (n == 4 || !ref_number(s + start, i - start, &v[n])) return 0;
        n++;
        while (i < len && (s[i] == ' ' || s[i] == '\t')) i++;
    }
    if (n != 4) return 0;
    for (n = 0; n < 4; n++)   /* the documented range: |coordinate| <= 1e7 px */
        if (!(fabs(v[n]) <= 1e7)) return 0;
    m->x0 = v[0]; m->y0 = v[1]; m->x1 = v[2]; m->y1 = v[3];
    *added = 1;
    return 1;
}

/* Reference reader: -1 not comparable (a long line), 0 refused, 1 ok. */
static int ref_read(const uint8_t *d, size_t size, epr_match *m, size_t cap, size_t *n)
{
    size_t pos = 0;
    int ok = 1;
    *n = 0;
    while (pos < size) {
        const uint8_t *nl = (const uint8_t *)memchr(d + pos, '\n', size - pos);
        size_t len = nl ? (size_t)(nl - (d + pos)) : size - pos;
        int added;
        if (len > REF_LINE_MAX) return -1;
        if (ok) {
            if (!ref_line((const char *)d + pos, len, *n < cap ? &m[*n] : &m[cap - 1], &added)) ok = 0;
            else *n += (size_t)added;
        }
        pos += len + (nl ? 1 : 0);
    }
    if (*n > cap) return -1;
    return ok && *n > 0;
}

static int in_image(double x, double y, int w, int h)
{
    return x >= -2.5 && x <= w - 0.5 + 2.0 && y >= -2.5 && y <= h - 0.5 + 2.0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[128], err[512];
    epr_match *a = NULL, *b = NULL, ref[1024];
    size_t na = 0, nb = 0, nr = 0, i;
    int ra, rb, rr, w = size > 0 ? data[0] * 4 : 0, h = size > 1 ? data[1] * 4 : 0;
    fuzz_write("matches.txt", data, size, path, sizeof path);
    ra = cli_read_matches(path, &a, &na, err, sizeof err);
    if (ra != 0) FUZZ_CHECK(fuzz_one_line(err) && a == NULL && na == 0);
    rb = cli_read_matches(path, &b, &nb, err, sizeof err);
    FUZZ_CHECK(ra == rb && na == nb);
    if (ra == 0) FUZZ_CHECK(memcmp(a, b, na * sizeof *a) == 0);
    free(b);
    rr = ref_read(data, size, ref, sizeof ref / sizeof ref[0], &nr);
    if (rr >= 0) {
        FUZZ_CHECK((ra == 0) == (rr == 1));
        if (ra == 0) FUZZ_CHECK(nr == na && memcmp(ref, a, na * sizeof *a) == 0);
    }
    for (i = 0; ra == 0 && i < na; i++)
        FUZZ_CHECK(isfinite(a[i].x0) && isfinite(a[i].y0) && isfinite(a[i].x1) && isfinite(a[i].y1));
    b = NULL;
    rb = cli_read_matches_in(path, w, h, &b, &nb, err, sizeof err);
    if (rb == 0) {
        FUZZ_CHECK(ra == 0 && nb == na && memcmp(a, b, na * sizeof *a) == 0);
        if (w > 0 && h > 0)
            for (i = 0; i < nb; i++)
                FUZZ_CHECK(in_image(b[i].x0, b[i].y0, w, h) && in_image(b[i].x1, b[i].y1, w, h));
    } else {
        FUZZ_CHECK(fuzz_one_line(err) && b == NULL);
        if (w == 0 || h == 0) FUZZ_CHECK(ra != 0);
    }
    free(a);
    free(b);
    return 0;
}
