/* placeholder */
#include "remap_simd.h"
int epr_rm_span_sse2(epr_remap_pixel_format fmt, const simd_run *q, unsigned char *o)
{
    (void)fmt; (void)q; (void)o;
    return 0;
}
