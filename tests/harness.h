/*
 * harness.h — the in-tree unit-test harness.
 *
 * A test file defines `static void test_x(void)` functions and a main that calls
 * SKIN_RUN(test_x) for each, then `return skin_test_finish();`, which prints
 * "N passed, N failed" and returns non-zero on any failure. Checks record a failure
 * with file and line and carry on: no macro hides a return, so a test cleans up after
 * itself whatever happens. One check is one assertion counted in the summary.
 *
 * SKIN_SKIP(...) says that part of a test cannot run here (a data file or tool missing). Under
 * CI (CI=true: CI must have everything) it is a failed check; elsewhere a note, and
 * skin_test_finish returns SKIN_TEST_SKIPPED (77, ctest's SKIP_RETURN_CODE: the test is
 * reported "Skipped") unless a check failed — never a silent pass.
 */
#ifndef SKIN_TEST_HARNESS_H
#define SKIN_TEST_HARNESS_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SKIN_TEST_SKIPPED 77

typedef struct skin_test_state {
    int passed;          /* checks that held */
    int failed;          /* checks that did not */
    int skipped;         /* parts that could not run here (SKIN_SKIP) */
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

/* 1 when CI is set to anything but "", "false" or "0". */
static inline int skin_test_in_ci(void)
{
    const char *ci = getenv("CI");
    return ci && ci[0] && strcmp(ci, "false") != 0 && strcmp(ci, "0") != 0;
}

static inline void skin_test_skip_(const char *why, const char *file, int line)
{
    if (skin_test_in_ci()) {
        skin_test_state_.failed++;
        fprintf(stderr, "FAIL %s:%d in %s: skipped under CI: %s\n", file, line, skin_test_state_.current, why);
    } else {
        skin_test_state_.skipped++;
        fprintf(stderr, "SKIP %s:%d in %s: %s\n", file, line, skin_test_state_.current, why);
    }
}

/* Skip what cannot run here, with the reason (printf format); see the top of this file. */
#define SKIN_SKIP(...)                                                                                              \
    do {                                                                                                            \
        char skin_skip_why_[512];                                                                                   \
        snprintf(skin_skip_why_, sizeof skin_skip_why_, __VA_ARGS__);                                               \
        skin_test_skip_(skin_skip_why_, __FILE__, __LINE__);                                                        \
    } while (0)

/* The bundled head's file `name` (head.obj, albedo.jpg, ...) into buf: the checkout's copy,
 * $SKIN_SOURCE_DIR/scenes/head/name, else $SKIN_SHARED_DIR/data/lps_head/name; buf is ""
 * when neither can be opened (the caller skips with SKIN_SKIP, so CI fails). */
static inline const char *skin_test_head_file(char *buf, size_t size, const char *name)
{
    const char *roots[2] = {getenv("SKIN_SOURCE_DIR"), getenv("SKIN_SHARED_DIR")};
    const char *dirs[2] = {"scenes/head", "data/lps_head"};
    for (int i = 0; i < 2; ++i) {
        if (!roots[i] || !roots[i][0])
            continue;
        snprintf(buf, size, "%s/%s/%s", roots[i], dirs[i], name);
        FILE *f = fopen(buf, "rb");
        if (f) {
            fclose(f);
            return buf;
        }
    }
    buf[0] = '\0';
    return buf;
}

#define SKIN_RUN(fn) (skin_test_state_.current = #fn, fn())

static inline int skin_test_finish(void)
{
    if (skin_test_state_.skipped)
        printf("%d passed, %d failed, %d skipped\n", skin_test_state_.passed, skin_test_state_.failed,
               skin_test_state_.skipped);
    else
        printf("%d passed, %d failed\n", skin_test_state_.passed, skin_test_state_.failed);
    if (skin_test_state_.failed != 0)
        return 1;
    if (skin_test_state_.skipped)
        return SKIN_TEST_SKIPPED;
    return skin_test_state_.passed == 0; /* a test that asserts nothing fails */
}

#endif
