/* Interior samplers for cores with the Armv7E-M DSP extension (Cortex-M4,
 * M7, M33 with DSP), and rows of chord-form plans with the span generation
 * fused into them: same arguments and the same output bytes as sample.c's
 * portable interior loops (bit for bit; tests/kat_remap.c's golden CRCs and
 * tests/target/dsp_check.c hold them to it). EPR_REMAP_DSP (remap.h's
 * switch block) selects them. */
#ifndef EPIRECT_SAMPLE_DSP_H
#define EPIRECT_SAMPLE_DSP_H

#include "remap_internal.h"

/* Default on where the core has the extension and the build optimizes: the
 * assembly loops need more free registers than GCC's -O0 leaves them
 * ("impossible constraints"); -O0 builds take the portable path (same
 * bytes). */
#ifndef EPR_REMAP_DSP
#if defined(__ARM_FEATURE_DSP) && __ARM_FEATURE_DSP && defined(__OPTIMIZE__)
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
 * fmt; returns how many. */
int epr_rm_dsp_run(epr_remap_pixel_format fmt, const span *s, int count, const unsigned char *const *tab,
                   unsigned char *dst);
void epr_rm_dsp_rgba8(const span *s, const unsigned char *const *tab, unsigned char *o);
void epr_rm_dsp_gray16(const span *s, const unsigned char *const *tab, unsigned char *o);
void epr_rm_dsp_rgb8(const span *s, const unsigned char *const *tab, unsigned char *o);
/* Output row v's columns u_lo..u_hi (u_lo <= u_hi) of a plan with a
 * chord-form homography (pl->gen GEN_HOMOGRAPHY, int_spans, gs.hom.chord),
 * format GRAY8, RGB8, RGBA8 or GRAY16: the spans of gen_spans, sampled as
 * the chord cursor makes them. */
void epr_rm_dsp_row_chord(const plan_t *pl, int v, const unsigned char *const *tab, unsigned char *dst);
#endif

/* sample.c: a span not wholly inside, border-aware (output row dst). */
void epr_rm_sample_mixed(const plan_t *pl, const span *s, const unsigned char *const *tab, unsigned char *dst);

#endif
