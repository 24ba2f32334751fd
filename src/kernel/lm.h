/* kernel/lm.h: the Levenberg-Marquardt damping schedule shared by the
 * refinements of F (fundamental.c) and of the rectification (rectify.c)
 * (internal). Both solve (JtJ + lambda (diag JtJ + floor)) dx = -Jtr and
 * move lambda by the same factors, so one schedule serves both. */
#ifndef EPR_KERNEL_LM_H
#define EPR_KERNEL_LM_H

static const double epr_k_lm_lambda0 = 1e-3;      /* initial damping */
static const double epr_k_lm_lambda_min = 1e-12;  /* least damping: keeps the system regular */
static const double epr_k_lm_lambda_max = 1e12;   /* beyond: no descent left, a minimum */
static const double epr_k_lm_down = 0.1;          /* after a step that lowered the cost */
static const double epr_k_lm_up = 10.0;           /* after one that did not */
static const double epr_k_lm_diag_floor = 1e-12;  /* damps a parameter the data do not see */
static const double epr_k_lm_rel_tol = 1e-10;     /* converged: relative cost decrease below */

/* A (n x n) = JtJ damped by lambda on the diagonal, b = -Jtr. */
static inline void epr_k_lm_damped(const double *JtJ, const double *Jtr, int n, double lambda,
                                   double *A, double *b)
{
    int i;
    for (i = 0; i < n * n; i++) A[i] = JtJ[i];
    for (i = 0; i < n; i++) {
        A[i * n + i] += lambda * (JtJ[i * n + i] + epr_k_lm_diag_floor);
        b[i] = -Jtr[i];
    }
}

/* The damping after a step that lowered the cost. */
static inline double epr_k_lm_accepted(double lambda)
{
    double down = lambda * epr_k_lm_down;
    return down > epr_k_lm_lambda_min ? down : epr_k_lm_lambda_min;
}

/* Raise *lambda after a step that did not lower the cost; 1 when it is
 * past epr_k_lm_lambda_max (no descent: stop). */
static inline int epr_k_lm_rejected(double *lambda)
{
    *lambda *= epr_k_lm_up;
    return *lambda > epr_k_lm_lambda_max;
}

#endif
