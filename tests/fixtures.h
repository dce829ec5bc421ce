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
 *   - grids: skinvdb voxelize's run on those files;
 *   - renders: a scene given as JSON text into a new film;
 *   - films: block sums, the 4σ comparison of two films per n × n block and channel (σ
 *     from both films' variances, so the films must be independent: different seeds or
 *     modes), the mean of a window with its standard error, and which blocks of a frame
 *     see only a UV square of the unit sphere or only what lies far from it.
 *
 * Nothing here asserts: the harness (harness.h) counts checks per test file, so these
 * functions return what happened (writers 1 when the file was written, voxelize and render
 * a result code, their message printed as a test note) and the tests check it. Films
 * returned are the caller's (skin_film_destroy).
 */
#ifndef SKIN_TEST_FIXTURES_H
#define SKIN_TEST_FIXTURES_H

#include <stddef.h>

#include "skin/camera.h"
#include "skin/film.h"
#include "skin/render.h"
#include "skin/vecmath.h"

/* ---------------------------------------------------------------- files */

/* The folder tests write to: $SKIN_TEST_TMP when set and not empty, else /tmp. */
const char *skin_fixture_tmp_dir(void);

/* "<tmp dir>/<name>" into buf (truncated to size); returns buf. */
char *skin_fixture_tmp_path(char *buf, size_t size, const char *name);

/* Remove "<tmp dir>/<name>" for each of the count names (those not there are no error). */
void skin_fixture_tmp_remove(const char *const *names, size_t count);

/* The triangles at the poles, where one edge of each band's quad has zero length. */
typedef enum skin_fixture_poles {
    SKIN_FIXTURE_POLES_ZERO_AREA = 0, /* every quad as two triangles, the zero-area ones too */
    SKIN_FIXTURE_POLES_FANS           /* the zero-area triangles left out: one fan at each pole */
} skin_fixture_poles_t;

/* A UV sphere of `bands` latitude bands (2 × bands longitude segments) and `radius`
 * (scene units) centred at the origin, as OBJ text with v/vt faces. Returns 1 written. */
int skin_fixture_sphere_obj_write(const char *path, int bands, double radius, skin_fixture_poles_t poles);

/* A rectangle of texture space: u in (u[0], u[1]), v in (v[0], v[1]), open. */
typedef struct skin_fixture_uv_square {
    double u[2], v[2];
} skin_fixture_uv_square_t;

/* 1 when (u, v) lies inside the square. */
int skin_fixture_uv_square_contains(const skin_fixture_uv_square_t *square, double u, double v);

/* 1 when (u, v) lies outside the square by more than margin_u in u or margin_v in v
 * (negative margins: inside it by more than that). */
int skin_fixture_uv_square_beyond(const skin_fixture_uv_square_t *square, double u, double v, double margin_u,
                                  double margin_v);

/* The UV of the point of the unit UV sphere above p (its radial projection), as the OBJ of
 * skin_fixture_sphere_obj_write maps it: u = atan2(x, -z) / 2π in [0, 1), v = 1 - θ / π. */
void skin_fixture_sphere_uv(skin_vec3_t p, double *u, double *v);

/* A coefficient texture of constant fractions, optionally with a square of ink. */
typedef struct skin_fixture_coefficients {
    int width, height;                   /* texels */
    double melanin, blend, hemoglobin;   /* the fractions in every texel */
    int ink;                             /* 1: ink_r, ink_g, ink_b channels and the band attributes */
    skin_fixture_uv_square_t ink_square; /* the texel centres inked */
    double ink_mua[3];                   /* mm⁻¹ in R, G, B inside the square (0 outside) */
    double ink_depth_mm[2];              /* ink_depth_min_mm, ink_depth_max_mm */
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

/* Grid sizes for skin_fixture_voxelize: unit_mm, voxel_mm and dermis_voxel_mm as in
 * skin_voxelize_options_t (voxel sizes 0: its defaults); dermis_depth_mm 0: its default. */
typedef struct skin_fixture_voxelize_options {
    double unit_mm;         /* millimetres per scene unit */
    double voxel_mm;        /* shell voxels */
    double dermis_voxel_mm; /* hemoglobin band voxels */
    double dermis_depth_mm; /* D */
} skin_fixture_voxelize_options_t;

/* skin_voxelize_run from mesh and coefficient files to output ("<base>.vdb", with
 * <base>.nvdb and its sidecar beside it). On failure the message is printed as a test note. */
skin_result_t skin_fixture_voxelize(const char *mesh, const char *coefficients, const char *output,
                                    const skin_fixture_voxelize_options_t *options);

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

/* What an n × n pixel block sees of a UV square on the unit sphere. */
typedef enum skin_fixture_block_class {
    SKIN_FIXTURE_BLOCK_MIXED = 0, /* some of both, or sphere near the square */
    SKIN_FIXTURE_BLOCK_INSIDE,    /* the square only */
    SKIN_FIXTURE_BLOCK_FAR        /* sphere beyond the far margins and the sky only */
} skin_fixture_block_class_t;

/* The class of the block at full-frame pixel (x0, y0): the one every pixel's corners and
 * centre have (the camera ray's analytic hit on the unit sphere, its UV from
 * skin_fixture_sphere_uv), else mixed. */
skin_fixture_block_class_t skin_fixture_sphere_block_class(const skin_camera_t *cam,
                                                           const skin_fixture_uv_square_t *square, double far_u,
                                                           double far_v, int x0, int y0, int n);

#endif
