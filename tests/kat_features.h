/* Known-answer vectors of the features module (golden CRC32s of the
 * feature and match lists of a synthetic pair), and the synthetic pair's
 * generator shared with the unit tests. */
#ifndef EPR_KAT_FEATURES_H
#define EPR_KAT_FEATURES_H
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include "epirect/features.h"
#include "epirect/mat3.h"

/* A textured gray image: random rectangles of random grey levels from a
 * seeded xorshift32, then a 3x3 box blur (tmp: w * h bytes). */
void kat_features_texture(uint32_t seed, int w, int h, uint8_t *img, uint8_t *tmp);
/* dst (dw x dh) = src (sw x sh) warped by H (source -> destination),
 * bilinear, replicated border, through epr_remap_frame. plan and scratch
 * buffers of the given sizes. Returns the remap's status. */
epr_status kat_features_warp(const epr_mat3 *H, const uint8_t *src, int sw, int sh, uint8_t *dst,
                             int dw, int dh, void *buf, size_t buf_bytes);
/* CRC32 (IEEE, reflected) of the fields of a feature list / match list. */
uint32_t kat_features_crc_features(const epr_feature *f, size_t n);
uint32_t kat_features_crc_matches(const epr_match *m, size_t n);
/* Returns the number of failures; each is printed to log. */
int kat_features(FILE *log);
#endif
