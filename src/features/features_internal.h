/* Internal interface between the feature stages (detect, describe, match)
 * and the generated pattern table. */
#ifndef EPR_FEATURES_INTERNAL_H
#define EPR_FEATURES_INTERNAL_H

#include <stddef.h>
#include <stdint.h>
#include "epirect/features.h"

/* Test pairs of the descriptor. */
#define EPR_FEATURES_PAIRS 256
/* Radius of the orientation disc and bound of every rotated test point. */
#define EPR_FEATURES_PATCH_RADIUS 15

/* Q14 cosine and sine of each bin centre (pattern.c, generated). */
extern const int16_t epr_features_bin_cs[EPR_FEATURES_ANGLE_BINS][2];
/* Per bin, per pair: px, py, qx, qy (pattern.c, generated). */
extern const int8_t epr_features_pattern[EPR_FEATURES_ANGLE_BINS][EPR_FEATURES_PAIRS][4];

/* Orientation bin and descriptor of the corner at integer (x, y) of a level
 * image (at least EPR_FEATURES_BORDER px inside it) into f->angle_bin,
 * f->angle and f->desc. */
void epr_features_describe(const uint8_t *img, size_t stride, int x, int y, epr_feature *f);

/* Hamming distance of two descriptors (match.c). */
uint32_t epr_features_hamming(const uint8_t *a, const uint8_t *b);

/* EPR_ERR_NOT_FINITE when a position of a[na] or b[nb] is NaN/Inf, else
 * EPR_OK (match.c). */
epr_status epr_features_positions_finite(const epr_feature *a, size_t na, const epr_feature *b,
                                         size_t nb);

#endif
