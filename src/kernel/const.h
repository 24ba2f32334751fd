/* kernel/const.h: constants shared by the modules (internal). */
#ifndef EPR_KERNEL_CONST_H
#define EPR_KERNEL_CONST_H

static const double epr_k_pi = 3.14159265358979323846;
/* |C1 - C0| <= epr_k_baseline_rel max(|C0|, |C1|): the two camera centres
 * coincide (no baseline) to rounding. */
static const double epr_k_baseline_rel = 1e-12;

#endif
