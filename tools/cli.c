/* CLI shared pieces: JSON writer and failure reports, strict match-file
 * parser, atomic output files, camera turns.
 * Host only: stdio and the heap are fine here. */
#define _POSIX_C_SOURCE 200809L  /* mkstemp, fdopen, fsync, mkdir */
#include "cli.h"
#include "png_io.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

void cli_error(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "epirect %s: ", cmd);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

static char *hidden_name(const char *fin, const char *tag);

const char *cli_status_name(epr_status s)
{
    const char *name = "unknown";
    if (epr_status_name(s, &name) != EPR_OK || name == NULL)
        return "unknown";
    return name;
}

/* ------------------------------------------------------------------ JSON */

void cli_json_init(cli_json *j, FILE *f)
{
    memset(j, 0, sizeof *j);
    j->f = f;
}

static void json_indent(cli_json *j)
{
    int i;
    fputc('\n', j->f);
    for (i = 0; i < j->depth; i++)
        fputs("  ", j->f);
}

/* Everything a value needs before it: a comma and a fresh line inside a
 * container, nothing right after a key. */
static void json_before_value(cli_json *j)
{
    if (j->after_key) {
        j->after_key = 0;
        return;
    }
    if (j->depth > 0) {
        if (j->count[j->depth] > 0)
            fputc(',', j->f);
        json_indent(j);
        j->count[j->depth]++;
    }
}

static void json_open(cli_json *j, char c)
{
    json_before_value(j);
    fputc(c, j->f);
    /* Nesting deeper than the table is clamped: output stays valid JSON
     * only in the comma sense, but nothing writes past the array. */
    if (j->depth < CLI_JSON_MAX_DEPTH - 1)
        j->depth++;
    j->count[j->depth] = 0;
}

static void json_close(cli_json *j, char c)
{
    int had = j->count[j->depth];
    if (j->depth > 0)
        j->depth--;
    if (had > 0)
        json_indent(j);
    fputc(c, j->f);
    j->after_key = 0;
}

void cli_json_begin_object(cli_json *j) { json_open(j, '{'); }
void cli_json_end_object(cli_json *j) { json_close(j, '}'); }
void cli_json_begin_array(cli_json *j) { json_open(j, '['); }
void cli_json_end_array(cli_json *j) { json_close(j, ']'); }

static void json_write_string(FILE *f, const char *s)
{
    const unsigned char *p = (const unsigned char *)(s ? s : "");
    fputc('"', f);
    for (; *p; p++) {
        switch (*p) {
        case '"': fputs("\\\"", f); break;
        case '\\': fputs("\\\\", f); break;
        case '\n': fputs("\\n", f); break;
        case '\r': fputs("\\r", f); break;
        case '\t': fputs("\\t", f); break;
        case '\b': fputs("\\b", f); break;
        case '\f': fputs("\\f", f); break;
        default:
            if (*p < 0x20)
                fprintf(f, "\\u%04x", (unsigned)*p);
            else
                fputc(*p, f);
        }
    }
    fputc('"', f);
}

void cli_json_key(cli_json *j, const char *key)
{
    if (j->depth > 0) {
        if (j->count[j->depth] > 0)
            fputc(',', j->f);
        json_indent(j);
        j->count[j->depth]++;
    }
    json_write_string(j->f, key);
    fputs(": ", j->f);
    j->after_key = 1;
}

void cli_json_string(cli_json *j, const char *s)
{
    json_before_value(j);
    json_write_string(j->f, s);
}

/* Shortest of %.15g/%.16g/%.17g that reads back to the same double, so
 * 0.1 prints as 0.1 and every value still round-trips exactly. */
static void json_format_number(char *buf, size_t len, double v)
{
    int prec;
    for (prec = 15; prec <= 17; prec++) {
        snprintf(buf, len, "%.*g", prec, v);
        if (strtod(buf, NULL) == v)
            return;
    }
}

static void json_write_number(FILE *f, double v)
{
    char buf[40];
    if (!isfinite(v)) {
        fputs("null", f);
        return;
    }
    json_format_number(buf, sizeof buf, v);
    fputs(buf, f);
}

void cli_json_number(cli_json *j, double v)
{
    json_before_value(j);
    json_write_number(j->f, v);
}

void cli_json_int(cli_json *j, long long v)
{
    json_before_value(j);
    fprintf(j->f, "%lld", v);
}

void cli_json_bool(cli_json *j, int v)
{
    json_before_value(j);
    fputs(v ? "true" : "false", j->f);
}

void cli_json_null(cli_json *j)
{
    json_before_value(j);
    fputs("null", j->f);
}

/* Numeric arrays stay on one line: matrices read better that way. */
void cli_json_numbers(cli_json *j, const double *v, size_t n)
{
    size_t i;
    json_before_value(j);
    fputc('[', j->f);
    for (i = 0; i < n; i++) {
        if (i)
            fputs(", ", j->f);
        json_write_number(j->f, v[i]);
    }
    fputc(']', j->f);
}

/* Match masks stay on one line without spaces: they can be long. */
void cli_json_flags(cli_json *j, const unsigned char *v, size_t n)
{
    size_t i;
    json_before_value(j);
    fputc('[', j->f);
    for (i = 0; i < n; i++)
        fputs(i ? (v[i] ? ",1" : ",0") : (v[i] ? "1" : "0"), j->f);
    fputc(']', j->f);
}

void cli_json_finish(cli_json *j)
{
    fputc('\n', j->f);
    fflush(j->f);
}

int cli_json_write(const char *path, cli_json_body body, const void *ctx, char *err, size_t errlen)
{
    cli_json_out o;
    cli_json j;
    if (cli_json_out_open(&o, path, err, errlen) != 0) return -1;
    cli_json_init(&j, o.f);
    body(&j, ctx);
    cli_json_finish(&j);
    return cli_json_out_close(&o, err, errlen);
}

/* The image to a hidden name next to png_path (cli_png_save is itself
 * atomic), the JSON finished, then both placed: the image swapped in (the
 * earlier one set aside), the JSON placed, the earlier image restored if
 * that fails. */
int cli_save_outputs(const char *cmd, const char *png_path, const cli_image *img,
                     const char *json_path, cli_json_body body, const void *ctx)
{
    char err[512];
    char *tmp = hidden_name(png_path, "epirect-new");
    cli_json_out jo;
    cli_json j;
    cli_swap sw;
    int rc = CLI_BAD_INPUT;
    memset(&jo, 0, sizeof jo);
    if (!tmp) { cli_error(cmd, "out of memory"); return CLI_BAD_INPUT; }
    if (cli_png_save(tmp, img, err, sizeof err) != 0) {
        free(tmp);
        return cli_fail_json(cmd, json_path, CLI_BAD_INPUT, "io_error", err, NULL, NULL);
    }
    if (json_path) {
        if (cli_json_out_open(&jo, json_path, err, sizeof err) != 0) goto fail;
        cli_json_init(&j, jo.f);
        body(&j, ctx);
        cli_json_finish(&j);
        if (jo.atomic ? cli_atomic_finish(&jo.a, err, sizeof err) != 0 : cli_stdout_check(err, sizeof err) != 0)
            goto fail;
    }
    if (cli_swap_in(&sw, 1, (const char *const *)&tmp, &png_path, err, sizeof err) != 0) goto fail;
    if (jo.atomic && cli_atomic_place(&jo.a, err, sizeof err) != 0) {
        cli_swap_undo(&sw);
        goto fail;
    }
    cli_swap_keep(&sw);
    free(tmp);
    return CLI_OK;
fail:
    cli_error(cmd, "%s", err);
    if (jo.atomic) cli_atomic_abort(&jo.a);
    remove(tmp);
    free(tmp);
    return rc;
}

typedef struct fail_doc { const char *status, *msg, *extra_key, *extra_value; } fail_doc;

static void write_fail_doc(cli_json *j, const void *ctx)
{
    const fail_doc *d = (const fail_doc *)ctx;
    cli_json_begin_object(j);
    cli_json_key(j, "status"); cli_json_string(j, d->status);
    if (d->extra_key) { cli_json_key(j, d->extra_key); cli_json_string(j, d->extra_value); }
    cli_json_key(j, "message"); cli_json_string(j, d->msg);
    cli_json_end_object(j);
}

int cli_fail_json(const char *cmd, const char *json, int rc, const char *status, const char *msg,
                  const char *extra_key, const char *extra_value)
{
    char err[512];
    fail_doc d;
    cli_error(cmd, "%s", msg);
    if (!json) return rc;
    d.status = status; d.msg = msg; d.extra_key = extra_key; d.extra_value = extra_value;
    if (cli_json_write(json, write_fail_doc, &d, err, sizeof err) != 0) cli_error(cmd, "%s", err);
    return rc;
}

const char *cli_fail_json_path(const char *json, int json_by_default)
{
    return json ? json : (json_by_default ? "-" : NULL);
}

int cli_exit_for(epr_status s)
{
    return s == EPR_ERR_TOO_FEW_MATCHES ? CLI_BAD_INPUT : CLI_FAILED;
}

void cli_fit_failure_message(char *buf, size_t len, const char *path, size_t n, epr_status st)
{
    const char *text = "";
    (void)epr_status_message(st, &text);
    snprintf(buf, len, "%s: %s (%zu matches given)", path, text, n);
}

/* --------------------------------------------------------- match parser */

#define MATCH_LINE_MAX 4096

/* A decimal number token: sign, digits, point, exponent. Rejects inf, nan
 * and hex floats that strtod would otherwise accept. */
static int parse_number_token(const char *tok, size_t len, double *v)
{
    char buf[128];
    char *end;
    size_t i;
    if (len == 0 || len >= sizeof buf)
        return -1;
    for (i = 0; i < len; i++) {
        char c = tok[i];
        if (!(isdigit((unsigned char)c) || c == '+' || c == '-' || c == '.' || c == 'e' || c == 'E'))
            return -1;
    }
    memcpy(buf, tok, len);
    buf[len] = '\0';
    errno = 0;
    *v = strtod(buf, &end);
    if (end != buf + len)
        return -1;
    if (!isfinite(*v))
        return -1;
    return 0;
}

/* Parse one non-comment line into a match; reason receives why not. */
static int parse_match_line(const char *line, epr_match *m, const char **reason)
{
    double v[4];
    int n = 0;
    const char *p = line;
    for (;;) {
        const char *start;
        while (*p == ' ' || *p == '\t')
            p++;
        if (*p == '\0')
            break;
        start = p;
        while (*p && *p != ' ' && *p != '\t')
            p++;
        if (n == 4) {
            *reason = "expected 4 numbers \"x0 y0 x1 y1\", found more";
            return -1;
        }
        if (parse_number_token(start, (size_t)(p - start), &v[n]) != 0) {
            *reason = "not a finite decimal number";
            return -1;
        }
        n++;
    }
    if (n != 4) {
        *reason = "expected 4 numbers \"x0 y0 x1 y1\", found fewer";
        return -1;
    }
    m->x0 = v[0];
    m->y0 = v[1];
    m->x1 = v[2];
    m->y1 = v[3];
    return 0;
}

/* One line of f into line (at most MATCH_LINE_MAX characters kept, a final
 * CR dropped). Returns 0 at end of file, else 1 with the line's flaws. */
static int read_line(FILE *f, char *line, int *too_long, int *has_nul)
{
    size_t len = 0;
    int c = getc(f);
    *too_long = *has_nul = 0;
    if (c == EOF)
        return 0;
    while (c != EOF && c != '\n') {
        if (c == '\0')
            *has_nul = 1;
        if (len < MATCH_LINE_MAX)
            line[len++] = (char)c;
        else
            *too_long = 1;
        c = getc(f);
    }
    line[len] = '\0';
    if (len > 0 && line[len - 1] == '\r')  /* CRLF files */
        line[--len] = '\0';
    return 1;
}

/* A growing array of matches; w, h > 0: the image size they must lie in. */
typedef struct match_list { epr_match *m; size_t n, cap; int w, h; } match_list;

/* How far beyond the pixel area a measured point may lie: localisation
 * noise near the border (synthetic pairs made with 0.5 px noise reach
 * about 0.9 px), not a point of another image size. */
#define MATCH_MARGIN_PX 2.0
/* Coordinates beyond this are not pixels of any image (and overflow the
 * estimators' normalisation near 1e308): refused, naming the line. */
#define MATCH_COORD_MAX 1e7
/* Above this many matches the reader says, before any work, that it takes a while. */
#define MATCH_MANY 200000

static int point_in(double x, double y, const match_list *l)
{
    const double lo = -0.5 - MATCH_MARGIN_PX;
    return x >= lo && x <= l->w - 0.5 + MATCH_MARGIN_PX && y >= lo && y <= l->h - 0.5 + MATCH_MARGIN_PX;
}

/* NULL if m lies in the w x h image of l (pixel centres at integers: the
 * pixel area is x in [-0.5, w-0.5], y in [-0.5, h-0.5], plus
 * MATCH_MARGIN_PX), else which point is outside. */
static const char *outside_image(const match_list *l, const epr_match *m)
{
    if (l->w <= 0 || l->h <= 0)
        return NULL;
    if (!point_in(m->x0, m->y0, l))
        return "left";
    if (!point_in(m->x1, m->y1, l))
        return "right";
    return NULL;
}

static int match_list_add(match_list *l, const epr_match *m)
{
    if (l->n == l->cap) {
        size_t ncap = l->cap ? l->cap * 2 : 256;
        epr_match *na = (epr_match *)realloc(l->m, ncap * sizeof *na);
        if (!na)
            return -1;
        l->m = na;
        l->cap = ncap;
    }
    l->m[l->n++] = *m;
    return 0;
}

/* Check one line and add its match (comments and blank lines add none).
 * Returns 0, or -1 with "PATH:LINE: reason" in err. */
static int take_match_line(const char *line, int too_long, int has_nul, match_list *l,
                           const char *path, long lineno, char *err, size_t errlen)
{
    const char *p = line, *reason = NULL;
    epr_match m;
    if (has_nul)
        reason = "binary data (NUL byte); not a match file";
    else if (too_long) {
        if (err) snprintf(err, errlen, "%s:%ld: line longer than %d characters", path, lineno, MATCH_LINE_MAX);
        return -1;
    }
    while (!reason && (*p == ' ' || *p == '\t'))
        p++;
    if (!reason && (*p == '\0' || *p == '#'))
        return 0;
    if (!reason && parse_match_line(line, &m, &reason) == 0) {
        const char *side = outside_image(l, &m);
        const double big = fmax(fmax(fabs(m.x0), fabs(m.y0)), fmax(fabs(m.x1), fabs(m.y1)));
        if (big > MATCH_COORD_MAX) {
            if (err) snprintf(err, errlen, "%s:%ld: coordinate %g is out of range (at most %g px in size: "
                              "no image is that large)", path, lineno, big, MATCH_COORD_MAX);
            return -1;
        }
        if (side) {
            if (err) snprintf(err, errlen, "%s:%ld: the %s point (%g, %g) is outside the %dx%d image "
                              "(x in [%g, %g], y in [%g, %g])", path, lineno, side,
                              side[0] == 'l' ? m.x0 : m.x1, side[0] == 'l' ? m.y0 : m.y1,
                              l->w, l->h, -0.5 - MATCH_MARGIN_PX, l->w - 0.5 + MATCH_MARGIN_PX,
                              -0.5 - MATCH_MARGIN_PX, l->h - 0.5 + MATCH_MARGIN_PX);
            return -1;
        }
        if (match_list_add(l, &m) == 0)
            return 0;
        reason = "out of memory";
    }
    if (err) snprintf(err, errlen, "%s:%ld: %s", path, lineno, reason);
    return -1;
}

int cli_read_matches(const char *path, epr_match **out, size_t *n, char *err, size_t errlen)
{
    return cli_read_matches_in(path, 0, 0, out, n, err, errlen);
}

int cli_read_matches_in(const char *path, int w, int h, epr_match **out, size_t *n, char *err,
                        size_t errlen)
{
    FILE *f;
    char line[MATCH_LINE_MAX + 2];
    match_list l = {NULL, 0, 0, 0, 0};
    long lineno = 0;
    int too_long, has_nul, bad = 0;

    if (err && errlen)
        err[0] = '\0';
    if (!path || !out || !n) {
        if (err) snprintf(err, errlen, "internal error: NULL argument");
        return -1;
    }
    *out = NULL;
    *n = 0;
    l.w = w;
    l.h = h;
    if (cli_is_directory(path)) {
        if (err) snprintf(err, errlen, "%s: is a directory, not a match file", path);
        return -1;
    }
    f = fopen(path, "rb");
    if (!f) {
        if (err) snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    while (!bad && read_line(f, line, &too_long, &has_nul))
        bad = take_match_line(line, too_long, has_nul, &l, path, ++lineno, err, errlen) != 0;
    if (!bad && ferror(f)) {
        if (err) snprintf(err, errlen, "%s: read error", path);
        bad = 1;
    }
    fclose(f);
    if (!bad && l.n > MATCH_MANY)
        fprintf(stderr, "epirect: note: %s: %zu matches; robust estimation takes time in proportion to the "
                "count (about 20 s of one desktop core per million matches)\n", path, l.n);
    if (!bad && l.n == 0) {
        if (err) snprintf(err, errlen, "%s: no matches (empty file or only comments)", path);
        bad = 1;
    }
    if (bad) {
        free(l.m);
        return -1;
    }
    *out = l.m;
    *n = l.n;
    return 0;
}

/* ------------------------------------------------------- atomic output */

char *cli_path_join(const char *dir, const char *name)
{
    size_t ld = strlen(dir), ln = strlen(name);
    int slash = ld > 0 && dir[ld - 1] != '/';
    char *p = (char *)malloc(ld + ln + 2);
    if (!p)
        return NULL;
    memcpy(p, dir, ld);
    if (slash)
        p[ld++] = '/';
    memcpy(p + ld, name, ln + 1);
    return p;
}

static void atomic_release(cli_atomic *a)
{
    free(a->path);
    free(a->tmp);
    free(a->buf);
    a->path = a->tmp = a->buf = NULL;
    a->f = NULL;
}

/* Open path as a write-through target (it exists and is a symlink,
 * character device or FIFO): the data goes to memory until commit. */
static int atomic_open_through(cli_atomic *a, const char *path, char *err, size_t errlen)
{
    size_t len = strlen(path) + 1;
    a->path = (char *)malloc(len);
    if (a->path) memcpy(a->path, path, len);
    a->f = a->path ? open_memstream(&a->buf, &a->len) : NULL;
    if (!a->f) {
        if (err) snprintf(err, errlen, "%s: out of memory", path);
        atomic_release(a);
        return -1;
    }
    return 0;
}

int cli_atomic_open(cli_atomic *a, const char *path, char *err, size_t errlen)
{
    const char *slash;
    size_t dirlen, len;
    int fd;
    mode_t mask;
    struct stat sb;

    memset(a, 0, sizeof *a);
    if (!path || !*path) {
        if (err) snprintf(err, errlen, "empty output path");
        return -1;
    }
    if (lstat(path, &sb) == 0 && (S_ISLNK(sb.st_mode) || S_ISCHR(sb.st_mode) || S_ISFIFO(sb.st_mode)))
        return atomic_open_through(a, path, err, errlen);
    if (lstat(path, &sb) == 0 && S_ISDIR(sb.st_mode)) {
        if (err) snprintf(err, errlen, "%s: cannot write: is a directory", path);
        return -1;
    }
    len = strlen(path);
    slash = strrchr(path, '/');
    dirlen = slash ? (size_t)(slash - path) + 1 : 0;
    a->path = (char *)malloc(len + 1);
    a->tmp = (char *)malloc(len + 16);
    if (!a->path || !a->tmp) {
        atomic_release(a);
        if (err) snprintf(err, errlen, "%s: out of memory", path);
        return -1;
    }
    memcpy(a->path, path, len + 1);
    /* Same directory as the target so rename() is atomic (same filesystem);
     * a leading dot keeps the partial file out of casual listings. */
    memcpy(a->tmp, path, dirlen);
    snprintf(a->tmp + dirlen, len + 16 - dirlen, ".%s.XXXXXX", path + dirlen);
    fd = mkstemp(a->tmp);
    if (fd < 0) {
        if (err) snprintf(err, errlen, "%s: cannot create: %s", path, strerror(errno));
        atomic_release(a);
        return -1;
    }
    /* mkstemp makes 0600; give the file the permissions fopen would. */
    mask = umask(022);
    umask(mask);
    if (fchmod(fd, (mode_t)(0666 & ~mask)) != 0) {
        /* not fatal: the file is still correct, only more private */
    }
    a->f = fdopen(fd, "wb");
    if (!a->f) {
        if (err) snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        close(fd);
        unlink(a->tmp);
        atomic_release(a);
        return -1;
    }
    return 0;
}

/* The data of a write-through target, written to the path itself. */
static int place_through(cli_atomic *a, char *err, size_t errlen)
{
    FILE *f = fopen(a->path, "wb");
    int bad = !f, saved = errno;
    if (f) {
        if (a->len > 0 && fwrite(a->buf, 1, a->len, f) != a->len) { bad = 1; saved = errno; }
        if (fflush(f) != 0 || ferror(f)) { if (!bad) saved = errno; bad = 1; }
        if (fclose(f) != 0) { if (!bad) saved = errno; bad = 1; }
    }
    if (bad && err) snprintf(err, errlen, "%s: write failed: %s", a->path, strerror(saved ? saved : EIO));
    atomic_release(a);
    return bad ? -1 : 0;
}

int cli_atomic_finish(cli_atomic *a, char *err, size_t errlen)
{
    int bad = 0, saved = 0;
    if (!a->f) {
        if (err) snprintf(err, errlen, "internal error: file not open");
        atomic_release(a);
        return -1;
    }
    if (fflush(a->f) != 0 || ferror(a->f)) {
        bad = 1;
        saved = errno;
    } else if (a->tmp && fsync(fileno(a->f)) != 0 && errno != EINVAL) {
        bad = 1;
        saved = errno;
    }
    if (fclose(a->f) != 0 && !bad) {
        bad = 1;
        saved = errno;
    }
    a->f = NULL;
    if (bad) {
        if (err) snprintf(err, errlen, "%s: write failed: %s", a->path, strerror(saved ? saved : EIO));
        if (a->tmp) unlink(a->tmp);
        atomic_release(a);
        return -1;
    }
    return 0;
}

int cli_atomic_place(cli_atomic *a, char *err, size_t errlen)
{
    if (!a->tmp) return place_through(a, err, errlen);
    if (rename(a->tmp, a->path) != 0) {
        if (err) snprintf(err, errlen, "%s: write failed: %s", a->path, strerror(errno));
        unlink(a->tmp);
        atomic_release(a);
        return -1;
    }
    atomic_release(a);
    return 0;
}

int cli_atomic_commit(cli_atomic *a, char *err, size_t errlen)
{
    if (cli_atomic_finish(a, err, errlen) != 0) return -1;
    return cli_atomic_place(a, err, errlen);
}

/* A hidden name next to fin: fin's directory, ".TAG-PID-NAME" (NAME last,
 * so the extension that picks an image format is kept). */
static char *hidden_name(const char *fin, const char *tag)
{
    const char *slash = strrchr(fin, '/');
    size_t dirlen = slash ? (size_t)(slash - fin) + 1 : 0, len = strlen(fin) + strlen(tag) + 40;
    char *b = (char *)malloc(len);
    if (!b) return NULL;
    memcpy(b, fin, dirlen);
    snprintf(b + dirlen, len - dirlen, ".%s-%ld-%s", tag, (long)getpid(), fin + dirlen);
    return b;
}

void cli_swap_undo(cli_swap *s)
{
    int k;
    for (k = s->n - 1; k >= 0; k--) {
        if (s->placed[k]) remove(s->fin[k]);
        if (s->bak[k]) rename(s->bak[k], s->fin[k]);
        free(s->bak[k]);
        s->bak[k] = NULL;
        s->placed[k] = 0;
    }
    s->n = 0;
}

void cli_swap_keep(cli_swap *s)
{
    int k;
    for (k = 0; k < s->n; k++) {
        if (s->bak[k]) remove(s->bak[k]);
        free(s->bak[k]);
        s->bak[k] = NULL;
    }
    s->n = 0;
}

int cli_swap_in(cli_swap *s, int n, const char *const tmp[], const char *const fin[], char *err, size_t errlen)
{
    struct stat sb;
    int k;
    memset(s, 0, sizeof *s);
    if (n > CLI_SWAP_MAX) {
        snprintf(err, errlen, "internal error: too many outputs");
        return -1;
    }
    for (k = 0; k < n; k++) {
        s->tmp[k] = tmp[k];
        s->fin[k] = fin[k];
        s->n = k + 1;
        if (lstat(fin[k], &sb) == 0) {
            if (!S_ISREG(sb.st_mode)) {
                snprintf(err, errlen, "%s: cannot write: exists and is not a regular file", fin[k]);
                cli_swap_undo(s);
                return -1;
            }
            s->bak[k] = hidden_name(fin[k], "epirect-old");
            if (!s->bak[k] || rename(fin[k], s->bak[k]) != 0) {
                snprintf(err, errlen, "%s: cannot write: %s", fin[k], s->bak[k] ? strerror(errno) : "out of memory");
                free(s->bak[k]);
                s->bak[k] = NULL;
                cli_swap_undo(s);
                return -1;
            }
        }
        if (rename(tmp[k], fin[k]) != 0) {
            snprintf(err, errlen, "%s: cannot write: %s", fin[k], strerror(errno));
            cli_swap_undo(s);
            return -1;
        }
        s->placed[k] = 1;
    }
    return 0;
}

int cli_is_directory(const char *path)
{
    struct stat sb;
    return stat(path, &sb) == 0 && S_ISDIR(sb.st_mode);
}

int cli_stdout_check(char *err, size_t errlen)
{
    if (fflush(stdout) != 0 || ferror(stdout)) {
        snprintf(err, errlen, "standard output: write failed: %s", strerror(errno ? errno : EIO));
        return -1;
    }
    return 0;
}

void cli_atomic_abort(cli_atomic *a)
{
    if (!a)
        return;
    if (a->f) {
        fclose(a->f);
        a->f = NULL;
    }
    if (a->tmp)
        unlink(a->tmp);
    atomic_release(a);
}

int cli_make_dir(const char *path, char *err, size_t errlen)
{
    struct stat st;
    if (!path || !*path) {
        if (err) snprintf(err, errlen, "empty directory path");
        return -1;
    }
    if (stat(path, &st) == 0) {
        if (S_ISDIR(st.st_mode))
            return 0;
        if (err) snprintf(err, errlen, "%s: exists and is not a directory", path);
        return -1;
    }
    if (mkdir(path, 0777) != 0 && errno != EEXIST) {
        if (err) snprintf(err, errlen, "%s: cannot create directory: %s", path, strerror(errno));
        return -1;
    }
    return 0;
}

/* ------------------------------------------------------ camera rotations */

epr_status cli_rotation_from_angles(double roll_deg, double pitch_deg, double yaw_deg, epr_mat3 *R)
{
    const double deg = 3.14159265358979323846 / 180.0;
    epr_vec3 ax = {{1, 0, 0}}, ay = {{0, 1, 0}}, az = {{0, 0, 1}};
    epr_mat3 Rz, Rx, Ry, T;
    epr_status s;
    if ((s = epr_rotation_rodrigues(&az, roll_deg * deg, &Rz)) < 0) return s;
    if ((s = epr_rotation_rodrigues(&ax, pitch_deg * deg, &Rx)) < 0) return s;
    if ((s = epr_rotation_rodrigues(&ay, yaw_deg * deg, &Ry)) < 0) return s;
    if ((s = epr_mat3_mul(&Rz, &Rx, &T)) < 0) return s;
    return epr_mat3_mul(&T, &Ry, R);
}

epr_status cli_turn_homography(const cli_turn *t, int w, int h, epr_mat3 *K, epr_mat3 *R,
                               epr_mat3 *M)
{
    epr_status s = epr_rotation_intrinsics(t->focal, 0.5 * (w - 1), 0.5 * (h - 1), K);
    if (s >= 0)
        s = cli_rotation_from_angles(t->roll, t->pitch, t->yaw, R);
    if (s >= 0)
        s = epr_rotation_homography(K, R, M);
    return s;
}

int cli_load_source(const char *cmd, const char *path, const char *out, int fill,
                    const char *json, cli_image *img)
{
    char err[700];
    if (out && cli_image_check_save_path(out, err, sizeof err) != 0)
        return cli_fail_json(cmd, json, -1, "bad_input", err, NULL, NULL);
    if (cli_png_load(path, img, err, sizeof err) != 0)
        return cli_fail_json(cmd, json, -1, "bad_input", err, NULL, NULL);
    if (img->bitdepth == 8 && fill > 255) {
        snprintf(err, sizeof err, "--fill %d is above 255 for the 8-bit image %s", fill, path);
        cli_image_free(img);
        return cli_fail_json(cmd, json, -1, "bad_input", err, NULL, NULL);
    }
    return 0;
}

int cli_warp_command(const char *cmd, const char *in, const char *out, int fill, const char *json,
                     cli_warp_step warp, const void *opts, void *doc, cli_json_body body)
{
    cli_image src, dst;
    int rc;
    if (cli_load_source(cmd, in, out, fill, json, &src) != 0)
        return CLI_BAD_INPUT;
    rc = warp(opts, &src, doc, &dst);
    cli_image_free(&src);
    if (rc != CLI_OK)
        return rc;
    rc = cli_save_outputs(cmd, out, &dst, json, body, doc);
    cli_image_free(&dst);
    return rc;
}

int cli_json_out_open(cli_json_out *o, const char *path, char *err, size_t errlen)
{
    memset(o, 0, sizeof *o);
    if (!path || !strcmp(path, "-")) { o->f = stdout; return 0; }
    if (cli_atomic_open(&o->a, path, err, errlen) != 0) return -1;
    o->f = o->a.f;
    o->atomic = 1;
    return 0;
}

int cli_json_out_close(cli_json_out *o, char *err, size_t errlen)
{
    if (!o->atomic) return cli_stdout_check(err, errlen);
    return cli_atomic_commit(&o->a, err, errlen);
}
