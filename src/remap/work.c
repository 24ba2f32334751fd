/* The per-stream scratch of the drivers: the table of source-row pointers
 * for the output row being produced, and the span buffer. Kept out of the
 * plan so that one const plan serves several streams at once. */
#include "remap_internal.h"

void epr_rm_work_layout(const plan_t *pl, unsigned char *base, size_t *off, remap_work *w)
{
    const unsigned char **tab = (const unsigned char **)carve(base, off,
        (size_t)pl->in_rows * sizeof(const unsigned char *));
    span *spans = (span *)carve(base, off, SPAN_CHUNK * sizeof(span));
    if (w) {
        w->tab = tab;
        w->spans = spans;
    }
}

size_t epr_rm_work_bytes(const plan_t *pl)
{
    size_t off = 0;
    epr_rm_work_layout(pl, NULL, &off, NULL);
    return MEM_ALIGN + off;
}

epr_status epr_rm_work_bind(const plan_t *pl, void *buf, size_t bytes, remap_work *w)
{
    size_t off = 0;
    if (!buf) return EPR_ERR_NULL;
    if (bytes < epr_rm_work_bytes(pl)) return EPR_ERR_WORKSPACE;
    epr_rm_work_layout(pl, align_ptr(buf), &off, w);
    return EPR_OK;
}

epr_status epr_remap_scratch_size(const epr_remap_plan *plan, size_t *bytes)
{
    if (!plan || !bytes) return EPR_ERR_NULL;
    if (!plan_ok(plan)) return EPR_ERR_ARG;
    *bytes = epr_rm_work_bytes(plan);
    return EPR_OK;
}
