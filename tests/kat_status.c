/* Known answers for epr_status_name / epr_status_message: every code has its
 * documented name, names are unique (so a name maps back to exactly one code),
 * and unknown codes and NULL outputs are rejected as the header says. */
#include "kat_status.h"
#include "epirect/status.h"
#include <string.h>

static const struct { epr_status s; const char *name; } k_names[] = {
    {EPR_OK, "ok"},
    {EPR_WARN_NOT_CONVERGED, "not_converged"},
    {EPR_ERR_NULL, "null_pointer"},
    {EPR_ERR_NOT_FINITE, "not_finite"},
    {EPR_ERR_SIZE, "bad_size"},
    {EPR_ERR_ARG, "bad_argument"},
    {EPR_ERR_WORKSPACE, "workspace_too_small"},
    {EPR_ERR_SINGULAR, "singular"},
    {EPR_ERR_NO_CONVERGENCE, "no_convergence"},
    {EPR_ERR_EPIPOLE_AT_CENTRE, "epipole_at_centre"},
    {EPR_ERR_TOO_FEW_MATCHES, "too_few_matches"},
    {EPR_ERR_DEGENERATE, "degenerate"},
    {EPR_ERR_TOO_FEW_INLIERS, "too_few_inliers"},
    {EPR_ERR_RANK, "rank_deficient"},
    {EPR_ERR_EPIPOLE_IN_IMAGE, "epipole_in_image"},
    {EPR_ERR_W_SIGN, "horizon_in_view"},
    {EPR_ERR_RING_LIMIT, "ring_limit"},
    {EPR_ERR_RING_MISS, "ring_miss"},
    {EPR_ERR_ORDER, "order"},
    {EPR_ERR_NOT_ROTATION, "not_rotation"},
    {EPR_ERR_PLANAR, "planar"},
    {EPR_ERR_LENS_FOLD, "lens_fold"},
    {EPR_ERR_IMPLAUSIBLE, "implausible"},
};
#define N_NAMES (sizeof k_names / sizeof k_names[0])

/* Code whose name is `name`, by asking the library for every known code. */
static int code_of_name(const char *name, epr_status *out)
{
    size_t i;
    int hits = 0;
    for (i = 0; i < N_NAMES; i++) {
        const char *n = NULL;
        if (epr_status_name(k_names[i].s, &n) == EPR_OK && n && strcmp(n, name) == 0) {
            *out = k_names[i].s;
            hits++;
        }
    }
    return hits;
}

int kat_status(FILE *log)
{
    int fails = 0;
    size_t i;
    const char *s = NULL;

    for (i = 0; i < N_NAMES; i++) {
        const char *name = NULL, *msg = NULL;
        epr_status back = EPR_OK;
        epr_status st = epr_status_name(k_names[i].s, &name);
        if (st != EPR_OK || !name || strcmp(name, k_names[i].name) != 0) {
            fprintf(log, "kat_status: name(%d) = %d \"%s\", want 0 \"%s\"\n", (int)k_names[i].s,
                    (int)st, name ? name : "(null)", k_names[i].name);
            fails++;
            continue;
        }
        if (code_of_name(name, &back) != 1 || back != k_names[i].s) {
            fprintf(log, "kat_status: name \"%s\" does not map back to %d alone\n", name,
                    (int)k_names[i].s);
            fails++;
        }
        st = epr_status_message(k_names[i].s, &msg);
        if (st != EPR_OK || !msg || msg[0] == '\0') {
            fprintf(log, "kat_status: message(%d) = %d, empty or NULL\n", (int)k_names[i].s, (int)st);
            fails++;
        }
    }

    /* Codes outside the enum: EPR_ERR_ARG and "unknown". */
    {
        static const int unknown[] = {2, -99, -26, -1000, 1000};
        for (i = 0; i < sizeof unknown / sizeof unknown[0]; i++) {
            epr_status st = epr_status_name((epr_status)unknown[i], &s);
            if (st != EPR_ERR_ARG || !s || strcmp(s, "unknown") != 0) {
                fprintf(log, "kat_status: name(%d) = %d \"%s\", want %d \"unknown\"\n", unknown[i],
                        (int)st, s ? s : "(null)", (int)EPR_ERR_ARG);
                fails++;
            }
            st = epr_status_message((epr_status)unknown[i], &s);
            if (st != EPR_ERR_ARG) {
                fprintf(log, "kat_status: message(%d) = %d, want %d\n", unknown[i], (int)st,
                        (int)EPR_ERR_ARG);
                fails++;
            }
        }
    }

    if (epr_status_name(EPR_OK, NULL) != EPR_ERR_NULL) {
        fprintf(log, "kat_status: name(OK, NULL) is not EPR_ERR_NULL\n");
        fails++;
    }
    if (epr_status_message(EPR_OK, NULL) != EPR_ERR_NULL) {
        fprintf(log, "kat_status: message(OK, NULL) is not EPR_ERR_NULL\n");
        fails++;
    }
    if (!EPR_FAILED(EPR_ERR_NULL) || EPR_FAILED(EPR_OK) || EPR_FAILED(EPR_WARN_NOT_CONVERGED)) {
        fprintf(log, "kat_status: EPR_FAILED does not separate errors from ok/warnings\n");
        fails++;
    }
    return fails;
}
