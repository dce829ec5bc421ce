/*
 * test_bio.c — the biophysical model against the paper's Table 2 (SPEC §3).
 *
 * Eqs. 1-3 and 7 must reproduce Table 2 to 0.1 %; Eq. 5 applied to Prahl's extinction
 * table must reproduce the hemoglobin rows (exactly at 700 nm, within the table's
 * interpolation error at 546.1 and 435.8 nm); Eqs. 4 and 6 at the parameter corners
 * reduce to the pure components; validation rejects out-of-range values and NaN.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "harness.h"
#include "skin/bio.h"

static void test_table2_equations(void)
{
    const skin_bio_table_t *t = &skin_bio_table2;
    for (int c = 0; c < SKIN_CHANNELS; ++c) {
        double nm = skin_bio_wavelength_nm[c];
        SKIN_CHECK_REL(skin_bio_eumelanin_mua(nm), t->eumelanin[c], 1e-3);
        SKIN_CHECK_REL(skin_bio_pheomelanin_mua(nm), t->pheomelanin[c], 1e-3);
        SKIN_CHECK_REL(skin_bio_other_mua(nm), t->other[c], 1e-3);
        SKIN_CHECK_REL(skin_bio_reduced_scattering_epidermis(nm), t->reduced_scattering_epidermis[c], 1e-3);
        SKIN_CHECK_REL(skin_bio_reduced_scattering_dermis(nm), t->reduced_scattering_dermis[c], 1e-3);
    }
}

static void test_eq5_extinction(void)
{
    const char *source = getenv("SKIN_SOURCE_DIR");
    char path[4096];
    snprintf(path, sizeof path, "%s/scenes/spectra/hemoglobin_prahl.tsv", source ? source : ".");
    skin_context_t ctx = {0};
    skin_bio_extinction_t ext;
    if (!SKIN_CHECK(skin_bio_extinction_load(&ctx, path, &ext) == SKIN_OK)) {
        SKIN_NOTE("%s", ctx.message);
        return;
    }
    SKIN_CHECK(ext.count > 300);
    const skin_bio_table_t *t = &skin_bio_table2;
    /* 700 nm is a table row: Eq. 5 gives Table 2 to its printed precision. */
    SKIN_CHECK_REL(skin_bio_blood_mua_from_extinction(skin_bio_extinction_at(&ext, 0, 700.0)), t->oxyhemoglobin[0],
                   1e-3);
    SKIN_CHECK_REL(skin_bio_blood_mua_from_extinction(skin_bio_extinction_at(&ext, 1, 700.0)),
                   t->deoxyhemoglobin[0], 1e-3);
    /* 546.1 and 435.8 nm fall between 2 nm rows; HbO2 is steep there (Soret band). */
    for (int c = 1; c < SKIN_CHANNELS; ++c) {
        double nm = skin_bio_wavelength_nm[c];
        double oxy = skin_bio_blood_mua_from_extinction(skin_bio_extinction_at(&ext, 0, nm));
        double deoxy = skin_bio_blood_mua_from_extinction(skin_bio_extinction_at(&ext, 1, nm));
        SKIN_CHECK_REL(oxy, t->oxyhemoglobin[c], 0.03);
        SKIN_CHECK_REL(deoxy, t->deoxyhemoglobin[c], 0.03);
    }
    skin_bio_extinction_free(&ext);
    SKIN_CHECK(ext.lambda_nm == NULL && ext.count == 0);
}

static void test_extinction_bad_file(void)
{
    skin_context_t ctx = {0};
    skin_bio_extinction_t ext;
    SKIN_CHECK(skin_bio_extinction_load(&ctx, "/nonexistent/hb.tsv", &ext) == SKIN_ERR_NOT_FOUND);
    SKIN_CHECK(strstr(ctx.message, "/nonexistent/hb.tsv") == ctx.message);
}

static void test_corners(void)
{
    skin_context_t ctx = {0};
    const skin_bio_table_t *t = &skin_bio_table2;
    skin_bio_optics_t o;
    skin_bio_params_t p = skin_bio_params_default();

    /* Cm = 0, Ch = 0: both layers are "other tissue" only. */
    SKIN_CHECK(skin_bio_compute(&ctx, &p, &o) == SKIN_OK);
    for (int c = 0; c < SKIN_CHANNELS; ++c) {
        SKIN_CHECK_REL(o.mu_a_epidermis[c], t->other[c], 1e-3);
        SKIN_CHECK_REL(o.mu_a_dermis[c], t->other[c], 1e-3);
        SKIN_CHECK_REL(o.mu_s_epidermis[c], t->reduced_scattering_epidermis[c], 1e-3);
        SKIN_CHECK_REL(o.mu_s_dermis[c], t->reduced_scattering_dermis[c], 1e-3);
    }
    /* Cm = 1: pure eumelanin (βm = 1) or pheomelanin (βm = 0). */
    p.melanin = 1.0;
    p.blend = 1.0;
    SKIN_CHECK(skin_bio_compute(&ctx, &p, &o) == SKIN_OK);
    for (int c = 0; c < SKIN_CHANNELS; ++c)
        SKIN_CHECK_REL(o.mu_a_epidermis[c], t->eumelanin[c], 1e-3);
    p.blend = 0.0;
    SKIN_CHECK(skin_bio_compute(&ctx, &p, &o) == SKIN_OK);
    for (int c = 0; c < SKIN_CHANNELS; ++c)
        SKIN_CHECK_REL(o.mu_a_epidermis[c], t->pheomelanin[c], 1e-3);
    /* Ch = 1: pure blood, fully oxygenated or not; bilirubin rides along. */
    p.hemoglobin = 1.0;
    p.oxygenation = 1.0;
    SKIN_CHECK(skin_bio_compute(&ctx, &p, &o) == SKIN_OK);
    for (int c = 0; c < SKIN_CHANNELS; ++c)
        SKIN_CHECK_REL(o.mu_a_dermis[c], t->oxyhemoglobin[c] + t->bilirubin[c], 1e-9);
    p.oxygenation = 0.0;
    SKIN_CHECK(skin_bio_compute(&ctx, &p, &o) == SKIN_OK);
    for (int c = 0; c < SKIN_CHANNELS; ++c)
        SKIN_CHECK_REL(o.mu_a_dermis[c], t->deoxyhemoglobin[c] + t->bilirubin[c], 1e-9);
    /* g rule: μs = μs' / (1 - g). */
    p.g = 0.8;
    SKIN_CHECK(skin_bio_compute(&ctx, &p, &o) == SKIN_OK);
    for (int c = 0; c < SKIN_CHANNELS; ++c)
        SKIN_CHECK_REL(o.mu_s_dermis[c], t->reduced_scattering_dermis[c] / 0.2, 1e-3);
}

static void test_mixing_matches_kernel_form(void)
{
    /* The float per-sample mixing equals the double host computation. */
    skin_context_t ctx = {0};
    skin_bio_channels_t ch;
    skin_bio_channels_init(&ch, 0.0);
    skin_bio_params_t p = {0.02, 0.5, 0.025, 0.75, 0.0};
    skin_bio_optics_t o;
    SKIN_CHECK(skin_bio_compute(&ctx, &p, &o) == SKIN_OK);
    for (int c = 0; c < SKIN_CHANNELS; ++c) {
        SKIN_CHECK_REL(skin_bio_mu_a_epidermis(&ch, c, 0.02f, 0.5f), o.mu_a_epidermis[c], 1e-5);
        SKIN_CHECK_REL(skin_bio_mu_a_dermis(&ch, c, 0.025f, 0.75f), o.mu_a_dermis[c], 1e-5);
        SKIN_CHECK_REL(ch.mu_s_epidermis[c], o.mu_s_epidermis[c], 1e-6);
    }
}

static void test_validation(void)
{
    skin_context_t ctx = {0};
    skin_bio_params_t p = skin_bio_params_default();
    p.melanin = 1.5;
    SKIN_CHECK(skin_bio_validate(&ctx, &p) == SKIN_ERR_BAD_VALUE);
    SKIN_CHECK(strstr(ctx.message, "melanin") != NULL);
    p.melanin = 0.1;
    p.hemoglobin = NAN;
    SKIN_CHECK(skin_bio_validate(&ctx, &p) == SKIN_ERR_BAD_VALUE);
    SKIN_CHECK(strstr(ctx.message, "hemoglobin") != NULL);
    p.hemoglobin = 0.1;
    p.blend = -0.01;
    SKIN_CHECK(skin_bio_validate(&ctx, &p) == SKIN_ERR_BAD_VALUE);
    p.blend = 0.5;
    p.oxygenation = 2.0;
    SKIN_CHECK(skin_bio_validate(&ctx, &p) == SKIN_ERR_BAD_VALUE);
    p.oxygenation = 0.75;
    p.g = 1.0;
    SKIN_CHECK(skin_bio_validate(&ctx, &p) == SKIN_ERR_BAD_VALUE);
    p.g = NAN;
    SKIN_CHECK(skin_bio_validate(&ctx, &p) == SKIN_ERR_BAD_VALUE);
    p.g = -0.3;
    SKIN_CHECK(skin_bio_validate(&ctx, &p) == SKIN_OK);
}

int main(void)
{
    SKIN_RUN(test_table2_equations);
    SKIN_RUN(test_eq5_extinction);
    SKIN_RUN(test_extinction_bad_file);
    SKIN_RUN(test_corners);
    SKIN_RUN(test_mixing_matches_kernel_form);
    SKIN_RUN(test_validation);
    return skin_test_finish();
}
