/*
 * lut.h — the albedo lookup table: slab diffuse reflectance over (Cm, βm, Ch) (SPEC §7).
 *
 * An entry is the diffuse reflectance Rd (R, G, B, linear) of the two-layer slab of
 * slab.h — epidermis t over a semi-infinite dermis, the rough dielectric interface, light
 * along the normal, first-surface specular excluded — for the optics that bio.h gives to
 * (melanin Cm, blend βm, hemoglobin Ch) at the table's fixed oxygenation and g. The
 * paper's table is 101 × 11 × 101 = 112,211 linear entries at t = 0.1 mm; the default
 * here is 81 × 13 × 81 = 85,293 with sqrt spacing on Cm and Ch (skin_lut_build_params_default).
 *
 * Axes. Axis a (SKIN_LUT_MELANIN, _BLEND, _HEMOGLOBIN) has `bins` >= 2 nodes over
 * [lo, hi] ⊆ [0, 1]: node k sits at lo + (hi - lo) s(k / (bins - 1)) with s(x) = x
 * (linear spacing) or s(x) = x² (sqrt spacing: nodes uniform in sqrt of the fraction,
 * dense near lo, where skin colour changes fastest).
 *
 * Storage. rd and rd_stderr hold entry_count × 3 floats, melanin slowest, hemoglobin
 * fastest, channel innermost: index ((im × nb + ib) × nh + ih) × 3 + c
 * (skin_lut_index). The stderr is the Monte Carlo standard error of each value.
 *
 * Files (".lut"): a little-endian binary with a fixed header (magic "SKINLUT\0", format
 * version, axes, build settings, skinvdb version string, entry count, CRC-32 of the
 * payload, CRC-32 of the header), then rd and rd_stderr as float32 (layout in
 * lut/lut_file.c). skin_lut_read validates all of it against
 * the file size before returning a table (SPEC §8, issue 8): a table from disk is
 * untrusted. Writes are atomic (atomic_file.h).
 *
 * Ownership: skin_lut_t owns rd and rd_stderr; skin_lut_destroy frees them and zeroes
 * the struct (a zeroed struct and NULL are accepted). Functions that fill a table leave
 * it zeroed on failure.
 */
#ifndef SKIN_LUT_H
#define SKIN_LUT_H

#include <stddef.h>
#include <stdint.h>

#include "skin/compat.h"
#include "skin/context.h"

SKIN_EXTERN_C_BEGIN

#define SKIN_LUT_FORMAT_VERSION 1
#define SKIN_LUT_MAX_BINS 4096            /* nodes per axis accepted */
#define SKIN_LUT_MAX_ENTRIES (1u << 26)   /* entries accepted (768 MiB of rd + stderr) */

enum { SKIN_LUT_MELANIN = 0, SKIN_LUT_BLEND = 1, SKIN_LUT_HEMOGLOBIN = 2, SKIN_LUT_AXES = 3 };

typedef enum skin_lut_spacing {
    SKIN_LUT_SPACING_LINEAR = 0, /* nodes uniform in the fraction */
    SKIN_LUT_SPACING_SQRT = 1    /* nodes uniform in sqrt(fraction - lo) */
} skin_lut_spacing_t;

typedef struct skin_lut_axis {
    int bins;                  /* >= 2 */
    double lo, hi;             /* 0 <= lo < hi <= 1 */
    skin_lut_spacing_t spacing;
} skin_lut_axis_t;

/* What the table was built with (stored in the file; `lut info` prints it). */
typedef struct skin_lut_settings {
    double thickness_mm;   /* epidermis t */
    double ior;            /* tissue refractive index */
    double roughness;      /* interface roughness */
    int distribution;      /* skin_microfacet_distribution_t */
    double g;              /* Henyey-Greenstein anisotropy of both layers */
    double oxygenation;    /* γ the hemoglobin axis is built at */
    uint64_t paths;        /* Monte Carlo paths per channel */
    uint64_t seed;
    double seconds;        /* build wall time */
} skin_lut_settings_t;

typedef struct skin_lut {
    skin_lut_axis_t axis[SKIN_LUT_AXES];
    skin_lut_settings_t settings;
    char version[32];      /* skinvdb version that built it */
    size_t entry_count;    /* product of the axes' bins */
    float *rd;             /* entry_count × 3, see "Storage" */
    float *rd_stderr;      /* entry_count × 3 */
} skin_lut_t;

/* ---------------------------------------------------------------- axes */

/* The value of node k (0 <= k < bins). */
double skin_lut_axis_value(const skin_lut_axis_t *axis, int k);

/* Where value v falls: the cell k (0 <= k <= bins - 2) and the fraction f ∈ [0, 1] in it,
 * in the axis' own spacing (so interpolation is linear in s⁻¹ of the value). Values
 * outside [lo, hi] clamp to the ends. Returns the clamped value. */
double skin_lut_axis_locate(const skin_lut_axis_t *axis, double v, int *k, double *f);

/* Index into rd / rd_stderr of node (im, ib, ih), channel 0. */
static inline size_t skin_lut_index(const skin_lut_t *lut, int im, int ib, int ih)
{
    return (((size_t)im * (size_t)lut->axis[SKIN_LUT_BLEND].bins + (size_t)ib) *
                (size_t)lut->axis[SKIN_LUT_HEMOGLOBIN].bins + (size_t)ih) * 3u;
}

/* ---------------------------------------------------------------- build */

typedef struct skin_lut_build_params {
    skin_lut_axis_t axis[SKIN_LUT_AXES];
    skin_lut_settings_t settings; /* seconds is ignored */
    int threads;                  /* <= 0: all cores */
} skin_lut_build_params_t;

/* The default table: 81 (Cm, sqrt spacing) × 13 (βm, linear) × 81 (Ch, sqrt) nodes over
 * [0, 1] — trilinear Rd within twice the table's stderr of the slab over Cm 0-0.5, βm 0-1,
 * Ch 0-0.3 (the paper's 101 × 11 × 101 linear nodes are 30x off near Ch = 0); t 0.1 mm,
 * ior 1.4, roughness 0.35, Beckmann, g 0, oxygenation 0.75, 2^18 paths per channel, seed 1. */
skin_lut_build_params_t skin_lut_build_params_default(void);

/* Check every parameter; the message names the option ("--melanin-bins: ..."). */
skin_result_t skin_lut_build_validate(skin_context_t *ctx, const skin_lut_build_params_t *params);

/* Build the table (white Monte Carlo: one set of walks per channel serves every entry).
 * Progress through ctx->progress; honours ctx->interrupted (SKIN_ERR_INTERRUPTED, no
 * table). */
skin_result_t skin_lut_build(skin_context_t *ctx, const skin_lut_build_params_t *params, skin_lut_t *out);

/* ---------------------------------------------------------------- files */

skin_result_t skin_lut_write(skin_context_t *ctx, const char *path, const skin_lut_t *lut);
skin_result_t skin_lut_read(skin_context_t *ctx, const char *path, skin_lut_t *out);
/* Validate a table held in memory (a file's bytes): the same checks skin_lut_read makes.
 * `name` goes first in the message. Fills *out on success. For the fuzzer and tests. */
skin_result_t skin_lut_parse(skin_context_t *ctx, const char *name, const void *bytes, size_t size, skin_lut_t *out);
void skin_lut_destroy(skin_lut_t *lut);
/* Non-zero when the file at `path` starts with the .lut magic (for `info` dispatch). */
int skin_lut_file_sniff(const char *path);

/* Per-channel ranges of a table (what `lut info` prints). */
typedef struct skin_lut_summary {
    double rd_min[3], rd_max[3];        /* smallest and largest Rd */
    double stderr_max[3], stderr_mean[3]; /* largest and mean standard error */
} skin_lut_summary_t;
void skin_lut_summarize(const skin_lut_t *lut, skin_lut_summary_t *out);

/* ---------------------------------------------------------------- evaluation */

/* Rd at (Cm, βm, Ch): trilinear in the table (in each axis' spacing); coordinates clamp
 * to the axes' ranges. rgb[3] receives linear reflectance. */
void skin_lut_forward(const skin_lut_t *lut, const double coef[3], double rgb[3]);

/* The same and its Jacobian: jacobian[c][a] = ∂rgb[c] / ∂coef[a] of the interpolant
 * (one-sided at cell faces; 0 along an axis clamped at its end). */
void skin_lut_forward_jacobian(const skin_lut_t *lut, const double coef[3], double rgb[3], double jacobian[3][3]);

SKIN_EXTERN_C_END

#endif
