/*
 * fixtures.h — what the render tests build their scenes from and how they read the
 * films back (tests/fixtures.c, the static library skin_test_fixtures).
 *
 *   - files: the test folder ($SKIN_TEST_TMP, else /tmp), a UV sphere as OBJ text (the
 *     mapping of src/host/shapes.c: vertex (i, j) at θ = π i / bands from the north pole,
 *     φ = 2π j / (2 bands) from -z towards +x, UV (j / (2 bands), 1 - i / bands), the seam
 *     split as a file would have it), coefficient textures as EXR (SPEC §7: melanin,
 *     blend, hemoglobin, optionally ink_r, ink_g, ink_b in mm⁻¹ with the band attributes
 *     ink_depth_min_mm / ink_depth_max_mm of skin/edit.h);
 *   - renders: a scene given as JSON text into a new film;
 *   - films: block sums, the 4σ comparison of two films per n × n block and channel (σ
 *     from both films' variances, so the films must be independent: different seeds or
 *     modes), the mean of a window with its standard error.
 *
 * Nothing here asserts: the harness (harness.h) counts checks per test file, so these
 * functions return what happened and the tests check it. Files are written whole or the
 * function returns 0; films returned are the caller's (skin_film_destroy).
 */
#ifndef SKIN_TEST_FIXTURES_H
#define SKIN_TEST_FIXTURES_H

#include <stddef.h>

#include "skin/film.h"
#include "skin/render.h"

/* ---------------------------------------------------------------- files */

/* The folder tests write to: $SKIN_TEST_TMP when set and not empty, else /tmp. */
const char *skin_fixture_tmp_dir(void);

/* "<tmp dir>/<name>" into buf (truncated to size); returns buf. */
char *skin_fixture_tmp_path(char *buf, size_t size, const char *name);

/* The triangles at the poles, where one edge of each band's quad has zero length. */
typedef enum skin_fixture_poles {
    SKIN_FIXTURE_POLES_ZERO_AREA = 0, /* every quad as two triangles, the zero-area ones too */
    SKIN_FIXTURE_POLES_FANS           /* the zero-area triangles left out: one fan at each pole */
} skin_fixture_poles_t;

/* A UV sphere of `bands` latitude bands (2 × bands longitude segments) and `radius`
 * (scene units) centred at the origin, as OBJ text with v/vt faces. Returns 1 written. */
int skin_fixture_sphere_obj_write(const char *path, int bands, double radius, skin_fixture_poles_t poles);

/* A coefficient texture of constant fractions, optionally with a square of ink. */
typedef struct skin_fixture_coefficients {
    int width, height;                 /* texels */
    double melanin, blend, hemoglobin; /* the fractions in every texel */
    int ink;                           /* 1: ink_r, ink_g, ink_b channels and the band attributes */
    double ink_u[2], ink_v[2];         /* the inked square: texel centres with u, v strictly inside */
    double ink_mua[3];                 /* mm⁻¹ in R, G, B inside the square (0 outside) */
    double ink_depth_mm[2];            /* ink_depth_min_mm, ink_depth_max_mm */
} skin_fixture_coefficients_t;

/* Write `spec` as an EXR. Returns 1 written. */
int skin_fixture_coefficients_write(const char *path, const skin_fixture_coefficients_t *spec);

/* The fractions (melanin, blend, hemoglobin) of a procedural texture at texel centre
 * (u, v), v up: u = (x + 0.5) / width, v = 1 - (y + 0.5) / height. */
typedef void (*skin_fixture_texel_fn)(double u, double v, const void *user, float fractions[3]);

/* A width × height texture of melanin, blend, hemoglobin from `texel` as an EXR. Returns 1
 * written. */
int skin_fixture_coefficients_write_procedural(const char *path, int width, int height, skin_fixture_texel_fn texel,
                                               const void *user);

/* ---------------------------------------------------------------- renders */

/* How skin_fixture_render runs a scene (designated initializers read best:
 * {.name = "uv.json", .threads = 2, .estimator = -1}). */
typedef struct skin_fixture_render_options {
    const char *name;             /* the scene's file name in messages ("uv.json") */
    const char *dir;              /* where its relative paths resolve (NULL: skin_fixture_tmp_dir()) */
    int threads;                  /* render threads (>= 1) */
    int estimator;                /* skin_render_options_t.estimator (-1: the scene's) */
    const skin_film_crop_t *crop; /* the part of the frame rendered (NULL: all of it) */
} skin_fixture_render_options_t;

/*
 * Parse `json`, render it into a new film of the scene camera's size (the crop of
 * `options`) and return it in *film with the run's summary. On any failure (parse, render
 * create, film create, run) *film is NULL and the message is printed as a test note
 * ("  note: <message>", as SKIN_NOTE), so the caller's one check says what went wrong.
 */
skin_result_t skin_fixture_render(const char *json, const skin_fixture_render_options_t *options, skin_film_t **film,
                                  skin_render_summary_t *summary);

/* ---------------------------------------------------------------- films */

/* Sum of beauty channel c over the n × n pixels from full-frame (x0, y0), and the sum of
 * their variances (the variance of the sum). */
void skin_fixture_block_sum(const skin_film_t *film, int x0, int y0, int n, int c, double *sum, double *var);

/* How two films compare over n × n pixel blocks (each channel on its own). */
typedef struct skin_fixture_agreement {
    int compared;       /* block-channels with signal: σ > 0 (the sky alone has none) and b's sum > 0 */
    int bad;            /* of those, |a - b| > 4σ + bias |b| (σ from both films' variances) */
    double mean_rel;    /* mean of (a - b) / b over them: the mean relative difference */
    double mean_sigma;  /* its standard error, sqrt(Σ (σ / b)²) / compared */
    double mean_abs;    /* mean |a - b| / b */
    double block_sigma; /* mean σ / b of one block */
} skin_fixture_agreement_t;

/* Compare films a and b (the same size) block by block; bias is relative to b's block sum
 * (0: the plain 4σ test). Blocks that do not fit whole at the right and bottom are left out. */
skin_fixture_agreement_t skin_fixture_compare_blocks(const skin_film_t *a, const skin_film_t *b, int n, double bias);

/* Which estimate of a pixel a window mean reads. */
typedef enum skin_fixture_estimate {
    SKIN_FIXTURE_BEAUTY = 0, /* the pixel's value */
    SKIN_FIXTURE_SUBSURFACE  /* the light that left through the skin (its error from the beauty variance) */
} skin_fixture_estimate_t;

/* Mean of channel c over the window [x0, x1) × [y0, y1) (full-frame pixels) and its standard
 * error sqrt(Σ variance) / pixels, from the per-pixel estimates. */
void skin_fixture_window_mean(const skin_film_t *film, int x0, int y0, int x1, int y1, int c,
                              skin_fixture_estimate_t what, double *mean, double *err);

#endif
