/*
 * test_lut_spacing.c — the default table's nodes resolve typical skin (SPEC §7, issue 14).
 *
 * Claim: trilinear interpolation in the default table (skin_lut_build_params_default)
 * matches the slab's Rd within twice the table's standard error at off-node points over
 * Cm 0-0.5, βm 0-1, Ch 0-0.3, and near zero (Cm <= 0.05, Ch <= 0.012).
 *
 * How, cheaply. The interpolation error does not depend on the number of walks, so the
 * test builds the default node layout (every node of the default table) with 2^14 walks
 * per channel instead of 2^18. It compares that table's interpolant with reference tables
 * whose nodes sit between the default's nodes, built from the same walks: tables whose
 * melanin and hemoglobin axes start at 0 share their baseline absorption (lut_build.c),
 * hence every walk, so an entry is the same function of its coefficients in all of them
 * and the difference is the interpolation error itself, not Monte Carlo noise (common
 * random numbers). The reference entries are what a direct slab run estimates
 * (test_lut.c holds entries to skin_slab_run within 4σ). The bound is the default table's
 * standard error at that point: the reference's stderr × sqrt(2^14 / 2^18).
 *
 * Power: with SKIN_TEST_SPACING_PAPER=1 the test takes the paper's layout (linear
 * 101 × 11 × 101) instead and fails: 31.7 x near zero (Cm 0.0099, Ch 0.0034, B) and 2.2 x
 * over typical skin (Cm 0.036, Ch 0.018, G). The default gives 0.49, 0.22 and 0.27.
 * 101 × 11 × 101 with the default's sqrt spacing gives 0.67: blend, not Cm or Ch,
 * limits it at Cm 0.5, hence 13 blend nodes.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "harness.h"
#include "skin/lut.h"

#define TEST_PATHS (1u << 14)
#define TEST_SEED 5

static skin_lut_build_params_t test_params(void)
{
    skin_lut_build_params_t p = skin_lut_build_params_default();
    const char *paper = getenv("SKIN_TEST_SPACING_PAPER");
    if (paper && paper[0] == '1')
        for (int a = 0; a < SKIN_LUT_AXES; ++a) {
            p.axis[a].bins = a == SKIN_LUT_BLEND ? 11 : 101;
            p.axis[a].spacing = SKIN_LUT_SPACING_LINEAR;
        }
    p.settings.paths = TEST_PATHS;
    p.settings.seed = TEST_SEED;
    p.threads = 2;
    return p;
}

/* Compare the interpolant of `table` with every entry of a reference table over the
 * given linear axes (melanin and hemoglobin from 0). Returns the largest
 * |diff| / (2 stderr of the default table), over nodes with Cm, Ch > 0. */
static double worst_ratio(const skin_lut_t *table, const skin_lut_axis_t ref_axes[3], const char *label)
{
    skin_context_t ctx = {0};
    skin_lut_build_params_t p = test_params();
    memcpy(p.axis, ref_axes, sizeof p.axis);
    skin_lut_t ref;
    double worst = 0.0, worst_at[4] = {0, 0, 0, 0};
    if (!SKIN_CHECK(skin_lut_build(&ctx, &p, &ref) == SKIN_OK))
        return INFINITY;
    /* The premise: the same walks. At Cm = Ch = 0 blend does not matter, so the reference's
     * first entry is the table's first entry, to float rounding. */
    for (int c = 0; c < 3; ++c)
        SKIN_CHECK_NEAR(ref.rd[c], table->rd[c], 1e-6 * table->rd[c]);
    double scale = sqrt((double)TEST_PATHS / (double)skin_lut_build_params_default().settings.paths);
    for (int im = 1; im < ref.axis[0].bins; ++im)
        for (int ib = 0; ib < ref.axis[1].bins; ++ib)
            for (int ih = 1; ih < ref.axis[2].bins; ++ih) {
                double coef[3] = {skin_lut_axis_value(&ref.axis[0], im), skin_lut_axis_value(&ref.axis[1], ib),
                                  skin_lut_axis_value(&ref.axis[2], ih)};
                double rgb[3];
                skin_lut_forward(table, coef, rgb);
                size_t at = skin_lut_index(&ref, im, ib, ih);
                for (int c = 0; c < 3; ++c) {
                    double bound = 2.0 * ref.rd_stderr[at + (size_t)c] * scale;
                    double ratio = fabs(rgb[c] - ref.rd[at + (size_t)c]) / bound;
                    if (ratio > worst) {
                        worst = ratio;
                        worst_at[0] = coef[0], worst_at[1] = coef[1], worst_at[2] = coef[2], worst_at[3] = c;
                    }
                }
            }
    SKIN_NOTE("%s: %zu points, largest |trilinear - reference| = %.2f x (2 stderr of the default table), at "
              "Cm %.4f, blend %.3f, Ch %.4f, channel %d",
              label, ref.entry_count, worst, worst_at[0], worst_at[1], worst_at[2], (int)worst_at[3]);
    skin_lut_destroy(&ref);
    return worst;
}

static void test_default_spacing(void)
{
    skin_context_t ctx = {0};
    skin_lut_build_params_t p = test_params();
    skin_lut_t table;
    if (!SKIN_CHECK(skin_lut_build(&ctx, &p, &table) == SKIN_OK))
        return;
    /* Reference nodes between the default's: typical skin, then near zero. */
    const skin_lut_axis_t typical[3] = {{15, 0.0, 0.497, SKIN_LUT_SPACING_LINEAR},
                                        {6, 0.043, 0.957, SKIN_LUT_SPACING_LINEAR},
                                        {18, 0.0, 0.2995, SKIN_LUT_SPACING_LINEAR}};
    const skin_lut_axis_t near_zero[3] = {{6, 0.0, 0.0493, SKIN_LUT_SPACING_LINEAR},
                                          {3, 0.13, 0.87, SKIN_LUT_SPACING_LINEAR},
                                          {8, 0.0, 0.0119, SKIN_LUT_SPACING_LINEAR}};
    const skin_lut_axis_t shifted[3] = {{12, 0.0, 0.4881, SKIN_LUT_SPACING_LINEAR},
                                        {5, 0.011, 0.989, SKIN_LUT_SPACING_LINEAR},
                                        {13, 0.0, 0.2871, SKIN_LUT_SPACING_LINEAR}};
    SKIN_CHECK(worst_ratio(&table, typical, "Cm 0-0.5, blend 0-1, Ch 0-0.3") <= 1.0);
    SKIN_CHECK(worst_ratio(&table, shifted, "the same, other points") <= 1.0);
    SKIN_CHECK(worst_ratio(&table, near_zero, "Cm 0-0.05, Ch 0-0.012") <= 1.0);
    skin_lut_destroy(&table);
}

int main(void)
{
    SKIN_RUN(test_default_spacing);
    return skin_test_finish();
}
