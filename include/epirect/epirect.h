/* epirect — umbrella header: image reprojection and uncalibrated epipolar
 * rectification for camera firmware. Include this, or the module headers. */
#ifndef EPIRECT_EPIRECT_H
#define EPIRECT_EPIRECT_H

#define EPIRECT_VERSION_STRING "0.1.0"

#include "epirect/status.h"
#include "epirect/mat3.h"
#include "epirect/svd.h"
#include "epirect/rotation.h"
#include "epirect/min_rotation.h"
#include "epirect/fundamental.h"
#include "epirect/rectify.h"
#include "epirect/remap.h"
#include "epirect/features.h"
#include "epirect/lens.h"
#include "epirect/stereo.h"

#endif
