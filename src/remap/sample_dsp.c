/* The interior samplers with the DSP extension's 16-bit lane instructions
 * (see sample_dsp.h). Why each is exact, against sample.c's formula
 *   top = p00 (256 - fx) + p01 fx, bot likewise,
 *   out = (top (256 - fy) + bot fy + 32768) >> 16:
 *  - UXTB16 spreads two bytes into 16-bit lanes; SMUAD/SMLAD multiply lane
 *    by lane, signed: bytes and the weights 256 - f, f (0..256) are valid
 *    int16, so p00 (256 - fx) + p01 fx comes out exact.
 *  - Two channels' tops in the lanes of one word (MUL + MLA on packed
 *    lanes): every lane result is <= 65280, so no carry crosses lanes.
 *  - A top or bot (0..65535) is not an int16, but t ^ 0x8000 read as int16
 *    is t - 32768; then SMLAD((t, b) - 32768, (256 - fy, fy), K) with
 *    K = 256 * 32768 + 32768 is exactly top (256 - fy) + bot fy + 32768
 *    (the weights sum to 256), < 2^24. */
#include "sample_dsp.h"

#if EPR_REMAP_DSP
#include <arm_acle.h>
#include <string.h>

#define LANE_BIAS 0x80008000u                 /* t -> t - 32768 in both int16 lanes */
#define VERT_K ((int32_t)(256 * 32768 + 32768))
#define W_OF(f) ((uint32_t)(f) * 0xffffu + 256u) /* lanes (256 - f, f) */

static inline uint32_t ld16(const unsigned char *p) { uint16_t v; memcpy(&v, p, 2); return v; }
static inline uint32_t ld32(const unsigned char *p) { uint32_t v; memcpy(&v, p, 4); return v; }

/* An opaque copy of v: keeps the compiler from rebuilding a loop
 * invariant (a constant multiplier, tab + 1) inside the loop, where it
 * would cost an instruction per pixel. */
#define OPAQUE(v) __asm__("" : "+r"(v))

#define INLINE static inline __attribute__((always_inline))

/* One interior span of n >= 1 pixels from (x, y) (16.16, SAFE removed,
 * the rounding bias kept) by (dx, dy) into o. The constants come from the
 * caller, made opaque there (see OPAQUE). */
/* GRAY8, the pixel at (x, y), stored at o++, x += dx, y += dy: both row
 * pointers by one LDRD (tab[iy], tab[iy + 1]); [p00 p01 p10 p11] in one
 * word, UXTB16 twice: lanes (p00, p10) and (p01, p11); both rows'
 * horizontal lerps in the lanes of one MUL + MLA (top | bot << 16), then
 * the vertical one by SMLAD. In
 * assembly so that the loop runs in registers, four pixels per loop test
 * (the compiler spills the constants when it unrolls). */
#define GRAY8_ASM_PX                                                     \
    "asr    %[t0], %[y], #16\n\t"                                        \
    "add    %[t0], %[tab], %[t0], lsl #2\n\t"                            \
    "ldrd   %[t1], %[t2], [%[t0]]\n\t"                                   \
    "asr    %[t0], %[x], #16\n\t"                                        \
    "ldrh   %[t1], [%[t1], %[t0]]\n\t"                                   \
    "ldrh   %[t2], [%[t2], %[t0]]\n\t"                                   \
    "orr    %[t0], %[t1], %[t2], lsl #16\n\t"  /* [p00 p01 p10 p11] */   \
    "uxtb16 %[t1], %[t0]\n\t"                  /* (p00, p10) */          \
    "uxtb16 %[t0], %[t0], ror #8\n\t"          /* (p01, p11) */          \
    "ubfx   %[t2], %[x], #8, #8\n\t"           /* fx */                  \
    "mul    %[t0], %[t0], %[t2]\n\t"                                     \
    "rsb    %[t2], %[t2], #256\n\t"                                      \
    "mla    %[t0], %[t1], %[t2], %[t0]\n\t"    /* (top, bot) */          \
    "ubfx   %[t1], %[y], #8, #8\n\t"           /* fy */                  \
    "mla    %[t1], %[t1], %[k1], %[k2]\n\t"    /* (256 - fy, fy) */      \
    "eor    %[t0], %[t0], #0x80008000\n\t"                               \
    "smlad  %[t0], %[t0], %[t1], %[k]\n\t"                               \
    "lsr    %[t0], %[t0], #16\n\t"                                       \
    "strb   %[t0], [%[o]], #1\n\t"                                       \
    "add    %[x], %[x], %[dx]\n\t"                                       \
    "add    %[y], %[y], %[dy]\n\t"

INLINE void gray8_span(int32_t x, int32_t y, int32_t dx, int32_t dy, unsigned char *o, int n,
                       const unsigned char *const *tab, uint32_t k1, uint32_t k2, int32_t k)
{
    unsigned char *const end = o + n;
    uint32_t t0, t1, t2;
    __asm__ volatile("ldr    %[t0], %[endm]\n\t"
                     "sub    %[t0], %[t0], %[o]\n\t"   /* n */
                     "tst    %[t0], #1\n\t"
                     "beq    1f\n\t"
                     GRAY8_ASM_PX
                     "1:\n\t"
                     "ldr    %[t0], %[endm]\n\t"
                     "sub    %[t0], %[t0], %[o]\n\t"
                     "tst    %[t0], #2\n\t"
                     "beq    2f\n\t"
                     GRAY8_ASM_PX
                     GRAY8_ASM_PX
                     "2:\n\t"
                     "ldr    %[t0], %[endm]\n\t"
                     "cmp    %[o], %[t0]\n\t"
                     "beq    4f\n"
                     "3:\n\t"
                     GRAY8_ASM_PX
                     GRAY8_ASM_PX
                     GRAY8_ASM_PX
                     GRAY8_ASM_PX
                     "ldr    %[t0], %[endm]\n\t"
                     "cmp    %[o], %[t0]\n\t"
                     "bne    3b\n"
                     "4:"
                     : [x] "+r"(x), [y] "+r"(y), [o] "+r"(o), [t0] "=&r"(t0), [t1] "=&r"(t1), [t2] "=&r"(t2)
                     : [dx] "r"(dx), [dy] "r"(dy), [endm] "m"(end), [tab] "r"(tab), [k1] "r"(k1),
                       [k2] "r"(k2), [k] "r"(k)
                     : "cc", "memory");
}

/* RGBA8, one pixel at (x, y) in assembly (eight temporaries t0..t7), as
 * RGB8's: the taps a = [R0 G0 B0 A0] (p), b = [R1 G1 B1 A1] (p + 4) of
 * each row, top and bottom interleaved into PA = [R0t G0t R0b G0b],
 * PB = [B0t A0t B0b A0b] (from the a words) and PC, PD (from the b words);
 * each channel one MUL + MLA for both rows' horizontal lerps and one SMLAD
 * for the vertical. Output word in t2. The row table and dx, dy come from
 * memory (one LDR, one LDRD), so that the loop fits in 13 registers. */
#define RGBA8_ASM_PX                                                     \
    "ldr    %[t0], %[tabm]\n\t"                                          \
    "asr    %[t1], %[y], #16\n\t"                                        \
    "add    %[t0], %[t0], %[t1], lsl #2\n\t"                             \
    "ldrd   %[t0], %[t1], [%[t0]]\n\t"         /* rows iy, iy + 1 */     \
    "asr    %[t2], %[x], #16\n\t"                                        \
    "ldr    %[t3], [%[t0], %[t2], lsl #2]\n\t" /* a0 */                  \
    "ldr    %[t4], [%[t1], %[t2], lsl #2]\n\t" /* a1 */                  \
    "add    %[t2], %[t2], #1\n\t"                                        \
    "ldr    %[t0], [%[t0], %[t2], lsl #2]\n\t" /* b0 */                  \
    "ldr    %[t1], [%[t1], %[t2], lsl #2]\n\t" /* b1 */                  \
    "pkhbt  %[t2], %[t3], %[t4], lsl #16\n\t"  /* PA */                  \
    "pkhtb  %[t3], %[t4], %[t3], asr #16\n\t"  /* PB */                  \
    "pkhbt  %[t4], %[t0], %[t1], lsl #16\n\t"  /* PC */                  \
    "pkhtb  %[t0], %[t1], %[t0], asr #16\n\t"  /* PD */                  \
    "ubfx   %[t1], %[x], #8, #8\n\t"           /* fx */                  \
    "rsb    %[t5], %[t1], #256\n\t"            /* 256 - fx */            \
    "uxtb16 %[t6], %[t2]\n\t"                  /* R0 (t, b) */           \
    "mul    %[t6], %[t6], %[t5]\n\t"                                     \
    "uxtb16 %[t7], %[t4]\n\t"                  /* R1 */                  \
    "mla    %[t6], %[t7], %[t1], %[t6]\n\t"    /* R (top, bot) */        \
    "uxtb16 %[t2], %[t2], ror #8\n\t"          /* G0 */                  \
    "mul    %[t2], %[t2], %[t5]\n\t"                                     \
    "uxtb16 %[t4], %[t4], ror #8\n\t"          /* G1 */                  \
    "mla    %[t2], %[t4], %[t1], %[t2]\n\t"    /* G */                   \
    "uxtb16 %[t4], %[t3]\n\t"                  /* B0 */                  \
    "mul    %[t4], %[t4], %[t5]\n\t"                                     \
    "uxtb16 %[t7], %[t0]\n\t"                  /* B1 */                  \
    "mla    %[t4], %[t7], %[t1], %[t4]\n\t"    /* B */                   \
    "uxtb16 %[t3], %[t3], ror #8\n\t"          /* A0 */                  \
    "mul    %[t3], %[t3], %[t5]\n\t"                                     \
    "uxtb16 %[t0], %[t0], ror #8\n\t"          /* A1 */                  \
    "mla    %[t3], %[t0], %[t1], %[t3]\n\t"    /* A */                   \
    "ubfx   %[t0], %[y], #8, #8\n\t"           /* fy */                  \
    "rsb    %[t0], %[t0], %[t0], lsl #16\n\t"                            \
    "add    %[t0], %[t0], #256\n\t"            /* (256 - fy, fy) */      \
    "eor    %[t6], %[t6], #0x80008000\n\t"                               \
    "eor    %[t2], %[t2], #0x80008000\n\t"                               \
    "eor    %[t4], %[t4], #0x80008000\n\t"                               \
    "eor    %[t3], %[t3], #0x80008000\n\t"                               \
    "smlad  %[t6], %[t6], %[t0], %[k]\n\t"                               \
    "smlad  %[t2], %[t2], %[t0], %[k]\n\t"                               \
    "smlad  %[t4], %[t4], %[t0], %[k]\n\t"                               \
    "smlad  %[t3], %[t3], %[t0], %[k]\n\t"                               \
    "pkhtb  %[t4], %[t4], %[t6], asr #16\n\t"  /* R, B */                \
    "pkhtb  %[t3], %[t3], %[t2], asr #16\n\t"  /* G, A */                \
    "orr    %[t2], %[t4], %[t3], lsl #8\n\t"   /* [R G B A] */           \
    "str    %[t2], [%[o]], #4\n\t"                                       \
    "ldrd   %[t0], %[t1], %[dxy]\n\t"                                    \
    "add    %[x], %[x], %[t0]\n\t"                                       \
    "add    %[y], %[y], %[t1]\n\t"

INLINE void rgba8_span(int32_t x, int32_t y, int32_t dx, int32_t dy, unsigned char *o, int n,
                       const unsigned char *const *tab, int32_t k)
{
    unsigned char *const end = o + 4 * n;
    const int32_t dxy[2] = {dx, dy};
    const unsigned char *const *const tabm = tab;
    uint32_t t0, t1, t2, t3, t4, t5, t6, t7;
    __asm__ volatile("sub    %[t0], %[end], %[o]\n\t"   /* 4 n */
                     "tst    %[t0], #4\n\t"
                     "beq    1f\n\t"
                     RGBA8_ASM_PX
                     "1:\n\t"
                     "cmp    %[o], %[end]\n\t"
                     "beq    3f\n"
                     "2:\n\t"
                     RGBA8_ASM_PX
                     RGBA8_ASM_PX
                     "cmp    %[o], %[end]\n\t"
                     "bne    2b\n"
                     "3:"
                     : [x] "+r"(x), [y] "+r"(y), [o] "+r"(o), [t0] "=&r"(t0), [t1] "=&r"(t1),
                       [t2] "=&r"(t2), [t3] "=&r"(t3), [t4] "=&r"(t4), [t5] "=&r"(t5), [t6] "=&r"(t6),
                       [t7] "=&r"(t7)
                     : [end] "r"(end), [k] "r"(k), [tabm] "m"(tabm), [dxy] "m"(dxy)
                     : "cc", "memory");
}


/* RGB8, one pixel at (x, y) in assembly (seven temporaries t0..t6): the
 * taps of a row in two in-bounds words a = [R0 G0 B0 R1] (p) and
 * b = [B0 R1 G1 B1] (p + 2); top and bottom rows interleaved by PKHBT/PKHTB
 * into P1 = [R0t G0t R0b G0b], P2 = [B0t R1t B0b R1b],
 * P3 = [G1t B1t G1b B1b], so that each channel's two taps are two UXTB16
 * words with lanes (top, bottom): MUL + MLA by 256 - fx, fx gives both
 * rows' horizontal lerps in lanes, and SMLAD the vertical one (see the
 * file's head). Output word [R G B 0] in t6. dx, dy come as a pair from
 * memory (one LDRD), so that the loop fits in 13 registers. */
#define RGB8_ASM_PX                                                      \
    "asr    %[t0], %[y], #16\n\t"                                        \
    "add    %[t0], %[tab], %[t0], lsl #2\n\t"                            \
    "ldrd   %[t0], %[t1], [%[t0]]\n\t"         /* rows iy, iy + 1 */     \
    "asr    %[t2], %[x], #16\n\t"                                        \
    "add    %[t2], %[t2], %[t2], lsl #1\n\t"   /* 3 ix */                \
    "ldr    %[t3], [%[t0], %[t2]]\n\t"         /* a0 */                  \
    "ldr    %[t4], [%[t1], %[t2]]\n\t"         /* a1 */                  \
    "add    %[t2], %[t2], #2\n\t"                                        \
    "ldr    %[t0], [%[t0], %[t2]]\n\t"         /* b0 */                  \
    "ldr    %[t1], [%[t1], %[t2]]\n\t"         /* b1 */                  \
    "pkhtb  %[t2], %[t1], %[t0], asr #16\n\t"  /* P3 */                  \
    "pkhbt  %[t0], %[t3], %[t4], lsl #16\n\t"  /* P1 */                  \
    "pkhtb  %[t1], %[t4], %[t3], asr #16\n\t"  /* P2 */                  \
    "ubfx   %[t3], %[x], #8, #8\n\t"           /* fx */                  \
    "rsb    %[t4], %[t3], #256\n\t"            /* 256 - fx */            \
    "uxtb16 %[t5], %[t0]\n\t"                  /* R0 (t, b) */           \
    "mul    %[t5], %[t5], %[t4]\n\t"                                     \
    "uxtb16 %[t6], %[t1], ror #8\n\t"          /* R1 */                  \
    "mla    %[t5], %[t6], %[t3], %[t5]\n\t"    /* R (top, bot) */        \
    "uxtb16 %[t0], %[t0], ror #8\n\t"          /* G0 */                  \
    "mul    %[t0], %[t0], %[t4]\n\t"                                     \
    "uxtb16 %[t6], %[t2]\n\t"                  /* G1 */                  \
    "mla    %[t0], %[t6], %[t3], %[t0]\n\t"    /* G */                   \
    "uxtb16 %[t1], %[t1]\n\t"                  /* B0 */                  \
    "mul    %[t1], %[t1], %[t4]\n\t"                                     \
    "uxtb16 %[t2], %[t2], ror #8\n\t"          /* B1 */                  \
    "mla    %[t1], %[t2], %[t3], %[t1]\n\t"    /* B */                   \
    "ubfx   %[t2], %[y], #8, #8\n\t"           /* fy */                  \
    "rsb    %[t2], %[t2], %[t2], lsl #16\n\t"                            \
    "add    %[t2], %[t2], #256\n\t"            /* (256 - fy, fy) */      \
    "eor    %[t5], %[t5], #0x80008000\n\t"                               \
    "eor    %[t0], %[t0], #0x80008000\n\t"                               \
    "eor    %[t1], %[t1], #0x80008000\n\t"                               \
    "smlad  %[t5], %[t5], %[t2], %[k]\n\t"                               \
    "smlad  %[t0], %[t0], %[t2], %[k]\n\t"                               \
    "smlad  %[t1], %[t1], %[t2], %[k]\n\t"                               \
    "pkhtb  %[t6], %[t1], %[t5], asr #16\n\t"  /* R, B */                \
    "and    %[t0], %[t0], #0xff0000\n\t"                                 \
    "orr    %[t6], %[t6], %[t0], lsr #8\n\t"   /* [R G B 0] */
/* the next pixel: x += dx, y += dy */
#define RGB8_ASM_STEP                                                    \
    "ldrd   %[t0], %[t1], %[dxy]\n\t"                                    \
    "add    %[x], %[x], %[t0]\n\t"                                       \
    "add    %[y], %[y], %[t1]\n\t"
/* a pixel whose fourth byte the next one overwrites */
#define RGB8_ASM_PX_WORD RGB8_ASM_PX "str    %[t6], [%[o]], #3\n\t" RGB8_ASM_STEP

/* n >= 1 pixels: the first n - 1 stored as words (each fourth byte is the
 * next pixel's, written after it), an odd one first, then two per loop
 * test; the last one as three bytes. */
INLINE void rgb8_span(int32_t x, int32_t y, int32_t dx, int32_t dy, unsigned char *o, int n,
                      const unsigned char *const *tab, int32_t k)
{
    unsigned char *const end = o + 3 * (n - 1);
    const int32_t dxy[2] = {dx, dy};
    uint32_t t0, t1, t2, t3, t4, t5, t6;
    __asm__ volatile("sub    %[t0], %[end], %[o]\n\t"   /* 3 (n - 1) */
                     "tst    %[t0], #1\n\t"
                     "beq    1f\n\t"
                     RGB8_ASM_PX_WORD
                     "1:\n\t"
                     "cmp    %[o], %[end]\n\t"
                     "beq    3f\n"
                     "2:\n\t"
                     RGB8_ASM_PX_WORD
                     RGB8_ASM_PX_WORD
                     "cmp    %[o], %[end]\n\t"
                     "bne    2b\n"
                     "3:\n\t"
                     RGB8_ASM_PX
                     "strh   %[t6], [%[o]]\n\t"
                     "lsr    %[t6], %[t6], #16\n\t"
                     "strb   %[t6], [%[o], #2]"
                     : [x] "+r"(x), [y] "+r"(y), [o] "+r"(o), [t0] "=&r"(t0), [t1] "=&r"(t1),
                       [t2] "=&r"(t2), [t3] "=&r"(t3), [t4] "=&r"(t4), [t5] "=&r"(t5), [t6] "=&r"(t6)
                     : [end] "r"(end), [tab] "r"(tab), [k] "r"(k), [dxy] "m"(dxy)
                     : "cc", "memory");
}


/* 16-bit: both taps of a row in one word, biased to int16 lanes:
 * SMLAD(p - 32768, (256 - fx, fx), 256 * 32768) = p0 (256 - fx) + p1 fx. */
INLINE void gray16_span(int32_t x, int32_t y, int32_t dx, int32_t dy, unsigned char *ob, int n,
                        const unsigned char *const *tab, const unsigned char *const *tab1)
{
    uint16_t *o = (uint16_t *)(void *)ob, *const end = o + n;
    while (o < end) {
        uint32_t fx = ((uint32_t)x >> 8) & 255u, fy = ((uint32_t)y >> 8) & 255u;
        int32_t ix = 2 * (x >> 16), iy = y >> 16, wx = (int32_t)W_OF(fx);
        uint32_t top = (uint32_t)__smlad((int32_t)(ld32(tab[iy] + ix) ^ LANE_BIAS), wx, 256 * 32768);
        uint32_t bot = (uint32_t)__smlad((int32_t)(ld32(tab1[iy] + ix) ^ LANE_BIAS), wx, 256 * 32768);
        *o++ = (uint16_t)((top * 256u + (bot - top) * fy + 32768u) >> 16);
        x += dx;
        y += dy;
    }
}


/* The interior spans s[0], s[1], ... (up to count, stopping before the first
 * that is not interior) of an output row dst: one call for the run, so the
 * set-up is paid once, not per span. Returns how many it sampled. F is the
 * format's span call. */
#define SPAN_RUN(NAME, F)                                                                         \
static int NAME(const span *s, int count, const unsigned char *const *tab, unsigned char *dst)     \
{                                                                                                  \
    const unsigned char *const *tab1 = tab + 1;                                                    \
    int i;                                                                                         \
    for (i = 0; i < count && s[i].interior; i++) {                                                 \
        const int32_t xs = s[i].x - ((int32_t)SAFE << 16), ys = s[i].y - ((int32_t)SAFE << 16);    \
        const int32_t dx = s[i].dx, dy = s[i].dy, u0 = s[i].u0, n = s[i].n;                        \
        F;                                                                                         \
    }                                                                                              \
    (void)tab1;                                                                                    \
    return i;                                                                                      \
}
#define SPAN_ARGS xs, ys, dx, dy
SPAN_RUN(gray8_run, gray8_span(SPAN_ARGS, dst + u0, n, tab, 0xffffu, 256u, VERT_K))
SPAN_RUN(rgb8_run, rgb8_span(SPAN_ARGS, dst + 3 * u0, n, tab, VERT_K))
SPAN_RUN(rgba8_run, rgba8_span(SPAN_ARGS, dst + 4 * u0, n, tab, VERT_K))
SPAN_RUN(gray16_run, gray16_span(SPAN_ARGS, dst + 2 * u0, n, tab, tab1))

int epr_rm_dsp_run(epr_remap_pixel_format fmt, const span *s, int count, const unsigned char *const *tab,
                   unsigned char *dst)
{
    if (fmt == EPR_REMAP_PIX_GRAY8) return gray8_run(s, count, tab, dst);
    if (fmt == EPR_REMAP_PIX_RGBA8) return rgba8_run(s, count, tab, dst);
    if (fmt == EPR_REMAP_PIX_RGB8) return rgb8_run(s, count, tab, dst);
    return gray16_run(s, count, tab, dst);
}

/* Fused rows of a chord-form plan: each span goes to the sampler as the
 * cursor makes it (no span array written and read back). Which sampler a
 * span takes changes no byte (the border-aware path gives the same bytes
 * inside), so the test need only be safe: with step d = round((q - p) / n)
 * every pixel lies between p and q, give or take n / 2 <= END_SLACK units,
 * so a span is interior when both its ends are at least END_SLACK inside
 * the interior box; each end is tested once. A span that is not takes
 * sample.c's border-aware path. F is the format's span call. Each format's
 * row is a function of its own: the assembly loops' thirteen registers do
 * not change how the compiler allocates the others, and the dispatch
 * below adds no frame of its own to the stack. */
#define END_SLACK ((uint32_t)EPR_REMAP_MAX_SPAN / 2u)
static inline uint32_t inner_box(int size)
{
    uint32_t w = (uint32_t)(size - 1) << 16;
    return w > 2u * END_SLACK ? w - 2u * END_SLACK : 0u;
}

#define CHORD_ROW(NAME, F)                                                                         \
__attribute__((noinline)) static void NAME(const plan_t *pl, int v, const unsigned char *const *tab,  \
                                           unsigned char *dst)                                      \
{                                                                                                  \
    const unsigned char *const *tab1 = tab + 1;                                                    \
    const uint32_t lo = ((uint32_t)SAFE << 16) + END_SLACK;                                        \
    const uint32_t wx = inner_box(pl->p.src_width), wy = inner_box(pl->p.src_height);              \
    const int ua = pl->rows[v].u_lo;                                                               \
    uint32_t k1 = 0xffffu, k2 = 256u, in0;                                                         \
    int32_t k = VERT_K;                                                                            \
    chord_cur c;                                                                                   \
    OPAQUE(tab1);                                                                                  \
    OPAQUE(k1);                                                                                    \
    OPAQUE(k2);                                                                                    \
    OPAQUE(k);                                                                                     \
    epr_rm_chord_begin(pl, v, ua, &c);                                                             \
    in0 = ((uint32_t)c.px - lo < wx) & ((uint32_t)c.py - lo < wy);                                 \
    while (c.t < c.L) {                                                                            \
        const int32_t x0 = c.px, y0 = c.py, u0 = ua + c.t, n = chord_next(&c);                     \
        const int32_t dx = rm_div_round(c.px - x0, n), dy = rm_div_round(c.py - y0, n);            \
        const uint32_t in1 = ((uint32_t)c.px - lo < wx) & ((uint32_t)c.py - lo < wy);              \
        if (in0 & in1) {                                                                           \
            const int32_t xs = x0 - ((int32_t)SAFE << 16), ys = y0 - ((int32_t)SAFE << 16);        \
            F;                                                                                     \
        } else {                                                                                   \
            span s;                                                                                \
            s.u0 = u0; s.n = n; s.x = x0; s.y = y0; s.dx = dx; s.dy = dy; s.interior = 0;          \
            epr_rm_sample_mixed(pl, &s, tab, dst);                                                 \
        }                                                                                          \
        in0 = in1;                                                                                 \
    }                                                                                              \
    (void)k1; (void)k2; (void)k;                                                                   \
}
CHORD_ROW(chord_gray8, gray8_span(SPAN_ARGS, dst + u0, n, tab, k1, k2, k))
CHORD_ROW(chord_rgb8, rgb8_span(SPAN_ARGS, dst + 3 * u0, n, tab, k))
CHORD_ROW(chord_rgba8, rgba8_span(SPAN_ARGS, dst + 4 * u0, n, tab, k))
CHORD_ROW(chord_gray16, gray16_span(SPAN_ARGS, dst + 2 * u0, n, tab, tab1))

void epr_rm_dsp_row_chord(const plan_t *pl, int v, const unsigned char *const *tab, unsigned char *dst)
{
    switch (pl->p.format) {
    case EPR_REMAP_PIX_GRAY8: chord_gray8(pl, v, tab, dst); return;
    case EPR_REMAP_PIX_RGB8: chord_rgb8(pl, v, tab, dst); return;
    case EPR_REMAP_PIX_RGBA8: chord_rgba8(pl, v, tab, dst); return;
    default: chord_gray16(pl, v, tab, dst); return;
    }
}

/* One span into o (the checks' entry points). */
static void one_span(epr_remap_pixel_format fmt, const span *s, const unsigned char *const *tab,
                     unsigned char *o)
{
    span one = *s;
    one.u0 = 0;
    one.interior = 1;
    (void)epr_rm_dsp_run(fmt, &one, 1, tab, o);
}

void epr_rm_dsp_gray8(const span *s, const unsigned char *const *tab, unsigned char *o)
{
    one_span(EPR_REMAP_PIX_GRAY8, s, tab, o);
}

void epr_rm_dsp_rgba8(const span *s, const unsigned char *const *tab, unsigned char *o)
{
    one_span(EPR_REMAP_PIX_RGBA8, s, tab, o);
}

void epr_rm_dsp_gray16(const span *s, const unsigned char *const *tab, unsigned char *o)
{
    one_span(EPR_REMAP_PIX_GRAY16, s, tab, o);
}

void epr_rm_dsp_rgb8(const span *s, const unsigned char *const *tab, unsigned char *o)
{
    one_span(EPR_REMAP_PIX_RGB8, s, tab, o);
}
#else
typedef int epr_rm_sample_dsp_unused;   /* ISO C: no empty translation unit */
#endif
