/* The table-driven argument parser of every subcommand (cli.h). */
#include "cli.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

const char cli_exit_help[] =
    "exit status: 0 ok; 1 usage error, bad or unreadable input (too few matches\n"
    "included), unwritable output; 2 the computation failed on valid input.\n";

const char cli_fail_json_help[] =
    "failure JSON: a command that writes JSON writes, on any failure (usage errors\n"
    "included), {\"status\": NAME, \"message\": TEXT} where the success JSON would\n"
    "have gone: to --json FILE|- when given, else to stdout when JSON is the\n"
    "command's default output (fundamental, rectify --size, bench), else nowhere\n"
    "(rectify with images, warp, rotate, interpolate: their main output is files).\n"
    "The message is also on stderr.\n";

/* ------------------------------------------------------- value parsers */

int cli_parse_double(const char *s, double *v)
{
    char *end;
    double x;
    if (!s || !v || *s == '\0' || isspace((unsigned char)*s))
        return -1;
    errno = 0;
    x = strtod(s, &end);
    if (*end != '\0' || !isfinite(x))
        return -1;
    *v = x;
    return 0;
}

int cli_parse_int(const char *s, long *v)
{
    char *end;
    long x;
    if (!s || !v || *s == '\0' || isspace((unsigned char)*s))
        return -1;
    errno = 0;
    x = strtol(s, &end, 10);
    if (*end != '\0' || errno == ERANGE)
        return -1;
    *v = x;
    return 0;
}

int cli_parse_size(const char *s, int *w, int *h)
{
    char buf[64];
    char *x;
    long lw, lh;
    size_t len;
    if (!s || !w || !h)
        return -1;
    len = strlen(s);
    if (len == 0 || len >= sizeof buf)
        return -1;
    memcpy(buf, s, len + 1);
    x = strchr(buf, 'x');
    if (!x)
        x = strchr(buf, 'X');
    if (!x)
        return -1;
    *x = '\0';
    if (cli_parse_int(buf, &lw) != 0 || cli_parse_int(x + 1, &lh) != 0)
        return -1;
    if (buf[0] == '+' || buf[0] == '-' || x[1] == '+' || x[1] == '-')
        return -1;
    if (lw < 1 || lh < 1 || lw > INT_MAX || lh > INT_MAX)
        return -1;
    *w = (int)lw;
    *h = (int)lh;
    return 0;
}

int cli_parse_doubles(const char *s, double *v, int n)
{
    char buf[1024];
    char *p;
    int i = 0;
    size_t len;
    if (!s || !v || n < 1)
        return -1;
    len = strlen(s);
    if (len >= sizeof buf)
        return -1;
    memcpy(buf, s, len + 1);
    p = buf;
    for (;;) {
        char *comma = strchr(p, ',');
        if (comma)
            *comma = '\0';
        if (i >= n || cli_parse_double(p, &v[i]) != 0)
            return -1;
        i++;
        if (!comma)
            break;
        p = comma + 1;
    }
    return i == n ? 0 : -1;
}

/* ------------------------------------------------------------- ranges */

/* Whether x lies in the option's range (bounds only where flags say). */
static int in_range(const cli_opt *o, double x)
{
    if ((o->flags & CLI_GE) && !(x >= o->lo)) return 0;
    if ((o->flags & CLI_GT) && !(x > o->lo)) return 0;
    if ((o->flags & CLI_LE) && !(x <= o->hi)) return 0;
    if ((o->flags & CLI_LT) && !(x < o->hi)) return 0;
    return 1;
}

/* "a number > 0", "a number strictly between 0 and 1", ... */
static void describe_number(const cli_opt *o, char *buf, size_t len)
{
    unsigned lo = o->flags & (CLI_GE | CLI_GT), hi = o->flags & (CLI_LE | CLI_LT);
    if (lo && hi && (o->flags & CLI_GT) && (o->flags & CLI_LT))
        snprintf(buf, len, "a number strictly between %g and %g", o->lo, o->hi);
    else if (lo && hi)
        snprintf(buf, len, "a number in %c%g, %g%c", lo == CLI_GE ? '[' : '(', o->lo, o->hi,
                 hi == CLI_LE ? ']' : ')');
    else if (lo)
        snprintf(buf, len, "a number %s %g", lo == CLI_GE ? ">=" : ">", o->lo);
    else if (hi)
        snprintf(buf, len, "a number %s %g", hi == CLI_LE ? "<=" : "<", o->hi);
    else
        snprintf(buf, len, "a finite number");
}

/* "sampson|vertical" -> "sampson or vertical"; "a|b|c" -> "a, b or c". */
static void describe_choices(const char *choices, char *buf, size_t len)
{
    size_t k = 0;
    const char *p, *last = strrchr(choices, '|');
    for (p = choices; *p && k + 5 < len; p++) {
        if (*p != '|') { buf[k++] = *p; continue; }
        memcpy(buf + k, p == last ? " or " : ", ", p == last ? 4 : 2);
        k += p == last ? 4 : 2;
    }
    buf[k] = '\0';
}

static void describe(const cli_opt *o, char *buf, size_t len)
{
    if (o->expect) { snprintf(buf, len, "%s", o->expect); return; }
    switch (o->kind) {
    case CLI_INT: case CLI_LONG: case CLI_UINT32:
        snprintf(buf, len, "an integer %.0f..%.0f", o->lo, o->hi); break;
    case CLI_SIZE:
        snprintf(buf, len, "WxH, each %.0f..%.0f", o->lo, o->hi); break;
    case CLI_LIST:
        snprintf(buf, len, "%.0f finite numbers, comma separated", o->hi); break;
    case CLI_CHOICE:
        describe_choices(o->choices, buf, len); break;
    default:
        describe_number(o, buf, len);
    }
}

/* ------------------------------------------------------------- values */

/* Index of v among o->choices ('|' separated), or -1. */
static int choice_index(const char *choices, const char *v)
{
    int k = 0;
    size_t n = strlen(v);
    const char *p = choices;
    for (;;) {
        const char *bar = strchr(p, '|');
        size_t len = bar ? (size_t)(bar - p) : strlen(p);
        if (len == n && !strncmp(p, v, n)) return k;
        if (!bar) return -1;
        p = bar + 1;
        k++;
    }
}

static int store_integer(const cli_opt *o, const char *v)
{
    long x;
    if (cli_parse_int(v, &x) != 0 || (double)x < o->lo || (double)x > o->hi) return -1;
    if (o->kind == CLI_INT) *(int *)o->dst = (int)x;
    else if (o->kind == CLI_LONG) *(long *)o->dst = x;
    else *(uint32_t *)o->dst = (uint32_t)x;
    return 0;
}

static int store_size(const cli_opt *o, const char *v)
{
    int *wh = (int *)o->dst, w, h;
    if (cli_parse_size(v, &w, &h) != 0) return -1;
    if (w < o->lo || h < o->lo || w > o->hi || h > o->hi) return -1;
    wh[0] = w;
    wh[1] = h;
    return 0;
}

/* Parse v into o->dst: 0, or -1 when v is not a value of the option. */
static int store_value(const cli_opt *o, const char *v)
{
    double x;
    int k;
    switch (o->kind) {
    case CLI_INT: case CLI_LONG: case CLI_UINT32:
        return store_integer(o, v);
    case CLI_DOUBLE:
        if (cli_parse_double(v, &x) != 0 || !in_range(o, x)) return -1;
        *(double *)o->dst = x;
        return 0;
    case CLI_SIZE:
        return store_size(o, v);
    case CLI_LIST:
        return cli_parse_doubles(v, (double *)o->dst, (int)o->hi);
    case CLI_CHOICE:
        if ((k = choice_index(o->choices, v)) < 0) return -1;
        *(int *)o->dst = k;
        return 0;
    default:   /* CLI_STRING, CLI_PATH */
        *(const char **)o->dst = v;
        return 0;
    }
}

/* ------------------------------------------------------------- parser */

static const cli_opt *find_opt(const cli_spec *s, const char *a)
{
    const cli_opt *o;
    for (o = s->opts; o && o->name; o++)
        if (!strcmp(a, o->name) || (o->alias && !strcmp(a, o->alias)))
            return o;
    return NULL;
}

/* A positional argument: anything not starting with '-', and "-". */
static int take_positional(const cli_spec *s, const char *a, int *npos, char *msg, size_t len)
{
    if (*npos >= s->max_pos) {
        snprintf(msg, len, "unexpected argument '%s' (see epirect %s --help)", a, s->cmd);
        return -1;
    }
    s->pos[(*npos)++] = a;
    return 0;
}

/* One option at argv[*i] (value, if any, at argv[*i + 1]). */
static int take_option(const cli_spec *s, int argc, char **argv, int *i, int *given,
                       char *msg, size_t len)
{
    const char *a = argv[*i];
    const cli_opt *o = find_opt(s, a);
    char what[160];
    if (!o) {
        snprintf(msg, len, "unknown option '%s' (see epirect %s --help)", a, s->cmd);
        return -1;
    }
    given[o - s->opts] = 1;
    if (o->seen) *o->seen = *i;
    if (o->kind == CLI_FLAG) {
        *(int *)o->dst = o->ival;
        return 0;
    }
    if (*i + 1 >= argc) {
        snprintf(msg, len, "%s needs a value (see epirect %s --help)", a, s->cmd);
        return -1;
    }
    (*i)++;
    if (store_value(o, argv[*i]) != 0) {
        describe(o, what, sizeof what);
        snprintf(msg, len, "%s: expected %s, got '%s'", a, what, argv[*i]);
        return -1;
    }
    return 0;
}

/* Required options and positional arguments that did not come. */
static int check_required(const cli_spec *s, int npos, int *given, char *msg, size_t len)
{
    const cli_opt *o;
    int k;
    for (k = npos; k < s->min_pos; k++) {
        snprintf(msg, len, "missing %s (see epirect %s --help)", s->pos_names[k], s->cmd);
        return -1;
    }
    for (o = s->opts, k = 0; o && o->name; o++, k++) {
        if ((o->flags & CLI_REQUIRED) && !given[k]) {
            snprintf(msg, len, "%s %s is required (see epirect %s --help)", o->name,
                     o->meta ? o->meta : "", s->cmd);
            return -1;
        }
    }
    return 0;
}

/* The parse itself. lenient: skip what does not parse (unknown options,
 * bad values, extra positionals, --help) and check nothing is missing. */
static int parse(const cli_spec *s, int argc, char **argv, int lenient, char *msg, size_t len)
{
    int i, npos = 0, given[CLI_MAX_OPTS] = {0};
    const cli_opt *o;
    for (o = s->opts; o && o->name; o++)
        if (o - s->opts >= CLI_MAX_OPTS) {
            snprintf(msg, len, "internal error: more than %d options", CLI_MAX_OPTS);
            return -1;
        }
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        int bad;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            if (lenient) continue;
            printf("%s\n%s", s->help, cli_exit_help);
            return CLI_HELP_SHOWN;
        }
        if (a[0] != '-' || a[1] == '\0')
            bad = take_positional(s, a, &npos, msg, len);
        else
            bad = take_option(s, argc, argv, &i, given, msg, len);
        if (bad && !lenient) return -1;
    }
    if (s->npos) *s->npos = npos;
    return lenient ? 0 : check_required(s, npos, given, msg, len);
}

int cli_parse_args(const cli_spec *s, int argc, char **argv, char *msg, size_t len)
{
    return parse(s, argc, argv, 0, msg, len);
}

void cli_parse_lenient(const cli_spec *s, int argc, char **argv)
{
    char msg[600];
    (void)parse(s, argc, argv, 1, msg, sizeof msg);
}

int cli_parse_or_report(const cli_spec *s, int argc, char **argv)
{
    char msg[600];
    int rc = cli_parse_args(s, argc, argv, msg, sizeof msg);
    if (rc < 0) cli_error(s->cmd, "%s", msg);
    return rc;
}

int cli_parse_with_input(const char *cmd, const char *help, const cli_opt *table, const char **in,
                         const char *const *json, int argc, char **argv)
{
    static const char *const pos_names[] = {"input IN.png"};
    const cli_spec spec = {cmd, help, table, in, 1, 1, pos_names, NULL};
    char msg[600];
    int rc = cli_parse_args(&spec, argc, argv, msg, sizeof msg);
    if (rc >= 0) return rc;
    cli_parse_lenient(&spec, argc, argv);
    return cli_fail_json(cmd, json ? *json : NULL, -1, "usage_error", msg, NULL, NULL);
}
