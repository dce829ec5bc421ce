/*
 * harness.h — the in-tree unit-test harness.
 *
 * A test file defines `static void test_x(void)` functions and a main that calls
 * SKIN_RUN(test_x) for each, then `return skin_test_finish();`, which prints
 * "N passed, N failed" and returns non-zero on any failure. Checks record a failure
 * with file and line and carry on: no macro hides a return, so a test cleans up after
 * itself whatever happens. One check is one assertion counted in the summary.
 */
#ifndef SKIN_TEST_HARNESS_H
#define SKIN_TEST_HARNESS_H

#include <math.h>
#include <stdio.h>

typedef struct skin_test_state {
    int passed;          /* checks that held */
    int failed;          /* checks that did not */
    const char *current; /* name of the running test function */
} skin_test_state_t;

static skin_test_state_t skin_test_state_;

static inline int skin_test_check_(int ok, const char *expr, const char *file, int line)
{
    if (ok) {
        skin_test_state_.passed++;
    } else {
        skin_test_state_.failed++;
        fprintf(stderr, "FAIL %s:%d in %s: %s\n", file, line, skin_test_state_.current, expr);
    }
    return ok;
}

static inline int skin_test_near_(double a, double b, double tol, const char *ea, const char *eb, const char *file,
                                  int line)
{
    int ok = fabs(a - b) <= tol; /* NaN never passes */
    if (ok) {
        skin_test_state_.passed++;
    } else {
        skin_test_state_.failed++;
        fprintf(stderr, "FAIL %s:%d in %s: %s = %.9g, %s = %.9g, |diff| %.3g > tol %.3g\n", file, line,
                skin_test_state_.current, ea, a, eb, b, fabs(a - b), tol);
    }
    return ok;
}

/* Check a condition; evaluates to the condition so a test may branch on it. */
#define SKIN_CHECK(cond) skin_test_check_(!!(cond), #cond, __FILE__, __LINE__)

/* Check |a - b| <= tol (absolute). */
#define SKIN_CHECK_NEAR(a, b, tol) skin_test_near_((double)(a), (double)(b), (double)(tol), #a, #b, __FILE__, __LINE__)

/* Check |a - b| <= rel * |b| (relative to the expected value b). */
#define SKIN_CHECK_REL(a, b, rel)                                                                                    \
    skin_test_near_((double)(a), (double)(b), fabs((double)(rel) * (double)(b)), #a, #b, __FILE__, __LINE__)

/* Report a free-form note (figures a reader of the test log wants to see). */
#define SKIN_NOTE(...) (fprintf(stderr, "  note: " __VA_ARGS__), fputc('\n', stderr))

#define SKIN_RUN(fn) (skin_test_state_.current = #fn, fn())

static inline int skin_test_finish(void)
{
    printf("%d passed, %d failed\n", skin_test_state_.passed, skin_test_state_.failed);
    return skin_test_state_.failed != 0 || skin_test_state_.passed == 0;
}

#endif
