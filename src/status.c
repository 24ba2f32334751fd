/* Status names and messages: static literals only, no state. */
#include "epirect/status.h"
#include <stddef.h>

typedef struct status_entry { epr_status s; const char *name; const char *message; } status_entry;

static const status_entry k_status[] = {
    {EPR_OK, "ok", "success"},
    {EPR_WARN_NOT_CONVERGED, "not_converged", "refinement stopped at its iteration cap; best result returned"},
    {EPR_ERR_NULL, "null_pointer", "a required pointer was NULL"},
    {EPR_ERR_NOT_FINITE, "not_finite", "an input contained NaN or infinity"},
    {EPR_ERR_SIZE, "bad_size", "a size, count or dimension is out of range"},
    {EPR_ERR_ARG, "bad_argument", "invalid argument"},
    {EPR_ERR_WORKSPACE, "workspace_too_small", "the caller-provided workspace is too small"},
    {EPR_ERR_SINGULAR, "singular", "matrix is numerically singular"},
    {EPR_ERR_NO_CONVERGENCE, "no_convergence", "iterative solver did not converge"},
    {EPR_ERR_EPIPOLE_AT_CENTRE, "epipole_at_centre", "epipole on the principal point (forward motion): no finite rotation sends it to infinity"},
    {EPR_ERR_TOO_FEW_MATCHES, "too_few_matches", "fewer matches than the solver needs"},
    {EPR_ERR_DEGENERATE, "degenerate", "points are coincident, collinear or otherwise degenerate"},
    {EPR_ERR_TOO_FEW_INLIERS, "too_few_inliers", "robust estimation kept too few inliers"},
    {EPR_ERR_RANK, "rank_deficient", "fundamental matrix has rank below 2"},
    {EPR_ERR_EPIPOLE_IN_IMAGE, "epipole_in_image", "an epipole lies inside or too near the image: no homography can rectify this pair"},
    {EPR_ERR_W_SIGN, "horizon_in_view", "the homography sends part of the output to infinity (w changes sign)"},
    {EPR_ERR_RING_LIMIT, "ring_limit", "the remap ring would exceed the caller's limit"},
    {EPR_ERR_RING_MISS, "ring_miss", "a needed source row is not in the ring"},
    {EPR_ERR_ORDER, "order", "rows supplied out of the expected order"},
    {EPR_ERR_NOT_ROTATION, "not_rotation", "matrix is not a rotation (or not K R K^-1)"},
    {EPR_ERR_PLANAR, "planar", "the matches are explained by one plane (or a repeated pattern on it): they do not determine the fundamental matrix"},
    {EPR_ERR_LENS_FOLD, "lens_fold", "the lens model folds back (is not monotonic) over the field, or a point lies outside its valid field"},
    {EPR_ERR_IMPLAUSIBLE, "implausible", "an input (e.g. intrinsics for this image size) or a result fails the library's plausibility checks"},
};

static const status_entry *find(epr_status s)
{
    size_t i;
    for (i = 0; i < sizeof k_status / sizeof k_status[0]; i++)
        if (k_status[i].s == s) return &k_status[i];
    return NULL;
}

epr_status epr_status_name(epr_status s, const char **name)
{
    const status_entry *e;
    if (!name) return EPR_ERR_NULL;
    e = find(s);
    *name = e ? e->name : "unknown";
    return e ? EPR_OK : EPR_ERR_ARG;
}

epr_status epr_status_message(epr_status s, const char **message)
{
    const status_entry *e;
    if (!message) return EPR_ERR_NULL;
    e = find(s);
    *message = e ? e->message : "unknown status";
    return e ? EPR_OK : EPR_ERR_ARG;
}
