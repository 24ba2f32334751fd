/* A plain whole-frame reference of the features detector (test code, uses
 * the heap): the list epr_features_detect_frame and the stream must give. */
#ifndef EPR_FEATURES_REF_H
#define EPR_FEATURES_REF_H
#include <stddef.h>
#include <stdint.h>
#include "epirect/features.h"

/* Features of the w x h image img (stride w) for cfg (NULL: defaults) into
 * out (room for cfg->max_features), *count of them. Returns 0. */
int ref_features_detect(const epr_features_config *cfg, const uint8_t *img, int w, int h,
                        epr_feature *out, size_t *count);
#endif
