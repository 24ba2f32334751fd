/* Self-test: runs every known-answer check that was built in (kat_<module>,
 * see tests/meson.build) and exits non-zero if any fails. The same program
 * runs on the host and bare metal on Cortex-M4 (qemu mps2-an386, output via
 * semihosting), so both targets are held to the same literal answers. */
#include <stdio.h>

#ifdef HAVE_KAT_STATUS
#include "kat_status.h"
#endif
#ifdef HAVE_KAT_MAT3
#include "kat_mat3.h"
#endif
#ifdef HAVE_KAT_SVD
#include "kat_svd.h"
#endif
#ifdef HAVE_KAT_ROTATION
#include "kat_rotation.h"
#endif
#ifdef HAVE_KAT_MIN_ROTATION
#include "kat_min_rotation.h"
#endif
#ifdef HAVE_KAT_FUNDAMENTAL
#include "kat_fundamental.h"
#endif
#ifdef HAVE_KAT_RECTIFY
#include "kat_rectify.h"
#endif
#ifdef HAVE_KAT_REMAP
#include "kat_remap.h"
#endif
#ifdef HAVE_KAT_FEATURES
#include "kat_features.h"
#endif
#ifdef HAVE_KAT_LENS
#include "kat_lens.h"
#endif

#ifdef SELFTEST_INJECT_FAILURE
/* Built only into the 'selftest_exit_status' test, which must fail: it proves
 * a failing check reaches the exit status (on Cortex-M4: through semihosting
 * to qemu's exit status). It reports nothing itself: main says whether the
 * failure was seen as intended. */
static int kat_injected_failure(FILE *log)
{
    (void)log;
    return 1;
}
#endif

typedef struct kat_entry {
    const char *name;
    int (*run)(FILE *log);
} kat_entry;

static const kat_entry k_kats[] = {
#ifdef HAVE_KAT_STATUS
    {"status", kat_status},
#endif
#ifdef HAVE_KAT_MAT3
    {"mat3", kat_mat3},
#endif
#ifdef HAVE_KAT_SVD
    {"svd", kat_svd},
#endif
#ifdef HAVE_KAT_ROTATION
    {"rotation", kat_rotation},
#endif
#ifdef HAVE_KAT_MIN_ROTATION
    {"min_rotation", kat_min_rotation},
#endif
#ifdef HAVE_KAT_FUNDAMENTAL
    {"fundamental", kat_fundamental},
#endif
#ifdef HAVE_KAT_RECTIFY
    {"rectify", kat_rectify},
#endif
#ifdef HAVE_KAT_REMAP
    {"remap", kat_remap},
#endif
#ifdef HAVE_KAT_FEATURES
    {"features", kat_features},
#endif
#ifdef HAVE_KAT_LENS
    {"lens", kat_lens},
#endif
#ifdef SELFTEST_INJECT_FAILURE
    {"injected_failure", kat_injected_failure},
#endif
    {NULL, NULL} /* keeps the array non-empty in any configuration */
};

/* The injected failure (built with SELFTEST_INJECT_FAILURE) is expected:
 * it is reported as detected, not as a failing check. */
static int is_injected(const kat_entry *k)
{
#ifdef SELFTEST_INJECT_FAILURE
    return k->run == kat_injected_failure;
#else
    (void)k;
    return 0;
#endif
}

int main(void)
{
    int passed = 0, failed = 0, injected = 0, has_injected = 0;
    size_t i;

    for (i = 0; k_kats[i].run != NULL; i++) {
        int fails = k_kats[i].run(stdout);
        if (is_injected(&k_kats[i])) {
            has_injected = 1;
            injected = fails != 0;
            continue;
        }
        printf("kat_%s: %s", k_kats[i].name, fails == 0 ? "ok" : "FAILED");
        if (fails != 0) printf(" (%d failing checks)", fails);
        printf("\n");
        if (fails == 0)
            passed++;
        else
            failed++;
    }
    printf("selftest: %d passed, %d failed\n", passed, failed);
    if (has_injected)
        printf(injected ? "selftest: injected failure detected as intended (exit 1)\n"
                        : "selftest: the injected failure was not detected\n");
    fflush(stdout);
    /* A self-test that checked nothing must not pass; the injected failure
     * must reach the exit status. */
    return (failed == 0 && passed > 0 && !injected) ? 0 : 1;
}
