/* Interior samplers for cores with the Armv7E-M DSP extension (Cortex-M4,
 * M7, M33 with DSP; RGB8 keeps the portable loop, which the lane form
 * does not beat): same arguments and the same output bytes as sample.c's
 * portable interior loops (bit for bit; tests/kat_remap.c's golden CRCs and
 * tests/target/dsp_check.c hold them to it). EPR_REMAP_DSP (remap.h's
 * switch block) selects them. */
#ifndef EPIRECT_SAMPLE_DSP_H
#define EPIRECT_SAMPLE_DSP_H

#include "remap_internal.h"

#ifndef EPR_REMAP_DSP
#if defined(__ARM_FEATURE_DSP) && __ARM_FEATURE_DSP
#define EPR_REMAP_DSP 1
#else
#define EPR_REMAP_DSP 0
#endif
#endif
#if EPR_REMAP_DSP && !(defined(__ARM_FEATURE_DSP) && __ARM_FEATURE_DSP)
#error "EPR_REMAP_DSP=1 needs a core with the DSP extension (__ARM_FEATURE_DSP)"
#endif

#if EPR_REMAP_DSP
void epr_rm_dsp_gray8(const span *s, const unsigned char *const *tab, unsigned char *o);
/* The run of interior spans at s (at most count, stopping before the first
 * that is not interior) of the output row dst, each at its u0, in format
 * fmt (not RGB8); returns how many. */
int epr_rm_dsp_run(epr_remap_pixel_format fmt, const span *s, int count, const unsigned char *const *tab,
                   unsigned char *dst);
void epr_rm_dsp_rgba8(const span *s, const unsigned char *const *tab, unsigned char *o);
void epr_rm_dsp_gray16(const span *s, const unsigned char *const *tab, unsigned char *o);
#endif

#endif
