/* Tests for status names/messages: every code has a distinct, well-formed
 * name and a non-empty message; unknown codes and NULL outputs are rejected. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "epirect/status.h"

/* Every code the header defines, kept in step with status.h by hand. */
static const epr_status k_all[] = {
    EPR_OK, EPR_WARN_NOT_CONVERGED, EPR_ERR_NULL, EPR_ERR_NOT_FINITE, EPR_ERR_SIZE,
    EPR_ERR_ARG, EPR_ERR_WORKSPACE, EPR_ERR_SINGULAR, EPR_ERR_NO_CONVERGENCE,
    EPR_ERR_EPIPOLE_AT_CENTRE, EPR_ERR_TOO_FEW_MATCHES, EPR_ERR_DEGENERATE,
    EPR_ERR_TOO_FEW_INLIERS, EPR_ERR_RANK, EPR_ERR_EPIPOLE_IN_IMAGE, EPR_ERR_W_SIGN,
    EPR_ERR_RING_LIMIT, EPR_ERR_RING_MISS, EPR_ERR_ORDER, EPR_ERR_NOT_ROTATION,
    EPR_ERR_PLANAR,
    EPR_ERR_LENS_FOLD,
    EPR_ERR_IMPLAUSIBLE,
};
#define N_ALL (sizeof k_all / sizeof k_all[0])

static void test_names_distinct_and_well_formed(void **state)
{
    const char *names[N_ALL];
    size_t i, j;
    (void)state;
    for (i = 0; i < N_ALL; i++) {
        const char *p;
        names[i] = NULL;
        assert_int_equal(epr_status_name(k_all[i], &names[i]), EPR_OK);
        assert_non_null(names[i]);
        assert_true(strlen(names[i]) > 0);
        assert_string_not_equal(names[i], "unknown");
        /* stable identifiers: lowercase letters and '_' only */
        for (p = names[i]; *p; p++) assert_true((*p >= 'a' && *p <= 'z') || *p == '_');
    }
    for (i = 0; i < N_ALL; i++)
        for (j = i + 1; j < N_ALL; j++) assert_string_not_equal(names[i], names[j]);
}

static void test_messages_present_and_distinct(void **state)
{
    const char *msgs[N_ALL];
    size_t i, j;
    (void)state;
    for (i = 0; i < N_ALL; i++) {
        msgs[i] = NULL;
        assert_int_equal(epr_status_message(k_all[i], &msgs[i]), EPR_OK);
        assert_non_null(msgs[i]);
        assert_true(strlen(msgs[i]) >= 5);
    }
    for (i = 0; i < N_ALL; i++)
        for (j = i + 1; j < N_ALL; j++) assert_string_not_equal(msgs[i], msgs[j]);
}

static void test_known_names(void **state)
{
    const char *n = NULL;
    (void)state;
    assert_int_equal(epr_status_name(EPR_OK, &n), EPR_OK);
    assert_string_equal(n, "ok");
    assert_int_equal(epr_status_name(EPR_ERR_SINGULAR, &n), EPR_OK);
    assert_string_equal(n, "singular");
    assert_int_equal(epr_status_name(EPR_ERR_EPIPOLE_IN_IMAGE, &n), EPR_OK);
    assert_string_equal(n, "epipole_in_image");
}

static void test_unknown_code(void **state)
{
    static const int bad[] = {2, 3, 100, -99, -100, 0x7fffffff, -0x7fffffff - 1};
    size_t i;
    (void)state;
    for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        const char *n = NULL, *m = NULL;
        assert_int_equal(epr_status_name((epr_status)bad[i], &n), EPR_ERR_ARG);
        assert_non_null(n);
        assert_string_equal(n, "unknown");
        assert_int_equal(epr_status_message((epr_status)bad[i], &m), EPR_ERR_ARG);
        assert_non_null(m);
        assert_true(strlen(m) > 0);
    }
}

static void test_null_output(void **state)
{
    (void)state;
    assert_int_equal(epr_status_name(EPR_OK, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_status_message(EPR_OK, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_status_name((epr_status)77, NULL), EPR_ERR_NULL);
}

static void test_failed_macro(void **state)
{
    size_t i;
    (void)state;
    for (i = 0; i < N_ALL; i++) assert_int_equal(EPR_FAILED(k_all[i]), (int)k_all[i] < 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_names_distinct_and_well_formed),
        cmocka_unit_test(test_messages_present_and_distinct),
        cmocka_unit_test(test_known_names),
        cmocka_unit_test(test_unknown_code),
        cmocka_unit_test(test_null_output),
        cmocka_unit_test(test_failed_macro),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
