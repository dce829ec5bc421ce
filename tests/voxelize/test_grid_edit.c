/*
 * test_grid_edit.c — biological edits applied to voxelize's grids (include/skin/grid_edit.h).
 *
 * Fixture: the UV sphere of skin_shape_sphere (radius 1 scene unit = 10 mm, unit_mm 10,
 * 48 bands) written as an OBJ with one vt per triangle corner, and a coefficient texture
 * of smooth closed-form channels (melanin 0.2 .. 0.8, so `--tan 2` clamps about half the
 * voxels and `--tan 1.2` none; hemoglobin 0.15 .. 0.65, so `--flush 2` clamps some),
 * voxelized at 0.4 mm (dermis 0.8 mm), t = 0.1 mm, D = 2 mm: about 60 k shell voxels.
 *
 * What must hold. An edited grid: every active value is exactly min(1, F · v) of the
 * input's value at the same voxel (computed here from the formula, not by the library's
 * helper), the background likewise, and the counts reported agree with a recount; every
 * other grid has the same voxels, values and background bit for bit. The .nvdb passes
 * the renderer's strict loader, builds a voxel volume, and reads at every active voxel of
 * the .vdb the .vdb's value (and the background off the band). Tanning the grids equals
 * tanning the texture and voxelizing again to float rounding (1e-6) where nothing clamps.
 * Oxygenation creates a grid over the hemoglobin voxels (or overwrites one); thickness
 * creates one over the sdf voxels within the band's reach and is refused beyond it. Bad
 * inputs fail with one message and leave no file behind.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "harness.h"
#include "test_files.h"
#include "skin/edit.h"
#include "skin/grid_edit.h"
#include "skin/grid_file.h"
#include "skin/image.h"
#include "skin/nvdb.h"
#include "skin/nvdb_load.h"
#include "skin/shapes.h"
#include "skin/voxel_volume.h"
#include "skin/voxelize.h"
#include "voxelize/vdb_adapter.h"

#define TEST_PI 3.14159265358979323846
#define UNIT_MM 10.0
#define VOXEL_MM 0.4
#define THICKNESS_MM 0.1

/* ---------------------------------------------------------------- fixtures */

static double f_melanin(double u, double v) { return 0.5 + 0.3 * sin(2.0 * TEST_PI * u + 0.3) * sin(TEST_PI * v); }
static double f_blend(double u, double v) { return 0.3 + 0.4 * v + 0.0 * u; }
static double f_hemoglobin(double u, double v) { return 0.4 + 0.25 * cos(2.0 * TEST_PI * u) * sin(TEST_PI * v); }

/* skin_shape_sphere's mesh as an OBJ: welded vertices, one vt per corner. */
static int write_sphere(const char *path)
{
    skin_context_t ctx = {0};
    skin_mesh_t mesh = {0};
    const double centre[3] = {0.0, 0.0, 0.0};
    if (skin_shape_sphere(&ctx, centre, 1.0, 48, &mesh) != SKIN_OK)
        return 0;
    FILE *f = fopen(path, "w");
    for (uint32_t i = 0; f && i < mesh.vertex_count; ++i)
        fprintf(f, "v %.9f %.9f %.9f\n", mesh.positions[i].x, mesh.positions[i].y, mesh.positions[i].z);
    for (uint32_t c = 0; f && c < 3 * mesh.triangle_count; ++c)
        fprintf(f, "vt %.9f %.9f\n", mesh.uvs[c].u, mesh.uvs[c].v);
    for (uint32_t t = 0; f && t < mesh.triangle_count; ++t) {
        const uint32_t *v = mesh.triangles + 3 * t;
        fprintf(f, "f %u/%u %u/%u %u/%u\n", v[0] + 1, 3 * t + 1, v[1] + 1, 3 * t + 2, v[2] + 1, 3 * t + 3);
    }
    int ok = f != NULL && fclose(f) == 0;
    skin_mesh_destroy(&mesh);
    return ok;
}

static int write_texture(const char *path)
{
    const char *names[] = {"melanin", "blend", "hemoglobin"};
    skin_context_t ctx = {0};
    skin_image_t img_ = {0}, *img = &img_;
    int w = 128, h = 64;
    if (skin_image_create(&ctx, img, w, h, 3, names) != SKIN_OK)
        return 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double u = (x + 0.5) / w, v = 1.0 - (y + 0.5) / h;
            float *p = skin_image_pixel(img, x, y);
            p[0] = (float)f_melanin(u, v);
            p[1] = (float)f_blend(u, v);
            p[2] = (float)f_hemoglobin(u, v);
        }
    int ok = skin_image_write_exr(&ctx, img, path, NULL) == SKIN_OK;
    skin_image_destroy(img);
    return ok;
}

static char mesh_[2048], coef_[2048], base_[2048];

static int voxelize(const char *coef, const char *out)
{
    skin_context_t ctx = {0};
    ctx.quiet = 1;
    skin_voxelize_options_t o = skin_voxelize_options_default();
    o.mesh_path = mesh_;
    o.coefficients_path = coef;
    o.output_path = out;
    o.unit_mm = UNIT_MM;
    o.voxel_mm = VOXEL_MM;
    o.thickness_mm = THICKNESS_MM;
    skin_result_t rc = skin_voxelize_run(&ctx, &o, NULL);
    if (rc != SKIN_OK)
        SKIN_NOTE("voxelize %s: %s", out, ctx.message);
    return rc == SKIN_OK;
}

/* ---------------------------------------------------------------- reading grids back */

typedef struct grid_copy {
    uint64_t n;
    int32_t *ijk;
    float *values;
    float background;
    int found;
} grid_copy_t;

static grid_copy_t grid_copy(const skin_vdb_set_t *set, const char *name)
{
    grid_copy_t g;
    memset(&g, 0, sizeof g);
    int index = set ? skin_vdb_set_find(set, name) : -1;
    if (index < 0)
        return g;
    skin_vdb_grid_stats_t st;
    skin_vdb_set_grid_stats(set, index, &st);
    g.found = 1;
    g.n = st.active_voxels;
    g.background = st.background;
    g.ijk = malloc(sizeof *g.ijk * 3 * (size_t)(g.n + 1));
    g.values = malloc(sizeof *g.values * (size_t)(g.n + 1));
    if (g.ijk && g.values)
        skin_vdb_set_get_values(set, index, g.ijk, g.values);
    return g;
}

static void grid_free(grid_copy_t *g)
{
    free(g->ijk);
    free(g->values);
    memset(g, 0, sizeof *g);
}

static skin_vdb_set_t *read_set(const char *path)
{
    skin_context_t ctx = {0};
    skin_vdb_set_t *set = NULL;
    if (skin_vdb_set_read(&ctx, path, NULL, 0, &set, NULL) != SKIN_OK)
        SKIN_NOTE("read %s: %s", path, ctx.message);
    return set;
}

/* Same voxels, same values, same background, bit for bit. */
static int grids_identical(const grid_copy_t *a, const grid_copy_t *b)
{
    return a->found && b->found && a->n == b->n && memcmp(a->ijk, b->ijk, sizeof *a->ijk * 3 * (size_t)a->n) == 0 &&
           memcmp(a->values, b->values, sizeof *a->values * (size_t)a->n) == 0 &&
           memcmp(&a->background, &b->background, sizeof a->background) == 0;
}

/* The .nvdb beside `vdb`: strict loader, voxel volume, and every active voxel of `name`
 * in the .vdb read back with its value (and the background at the sphere's centre). */
static void check_nvdb(const char *vdb, const char *const *names, int count)
{
    char nvdb[2048];
    snprintf(nvdb, sizeof nvdb, "%.*snvdb", (int)(strlen(vdb) - 3), vdb);
    skin_context_t ctx = {0};
    ctx.quiet = 1;
    skin_nvdb_grids_t *grids = NULL;
    if (!SKIN_CHECK(skin_nvdb_load(&ctx, nvdb, &grids) == SKIN_OK)) {
        SKIN_NOTE("%s", ctx.message);
        return;
    }
    skin_voxel_params_t vp = skin_voxel_params_default();
    vp.unit_mm = UNIT_MM;
    skin_voxel_volume_t *volume = NULL;
    if (!SKIN_CHECK(skin_voxel_volume_create(&ctx, nvdb, grids, &vp, &volume) == SKIN_OK))
        SKIN_NOTE("%s", ctx.message);
    skin_voxel_volume_destroy(&volume);
    skin_nvdb_grids_destroy(&grids);
    skin_nvdb_file_t file = {0};
    skin_vdb_set_t *set = read_set(vdb);
    if (!SKIN_CHECK(skin_nvdb_read(&ctx, nvdb, &file) == SKIN_OK && set)) {
        skin_vdb_set_destroy(&set);
        return;
    }
    for (int k = 0; k < count; ++k) {
        grid_copy_t g = grid_copy(set, names[k]);
        const skin_nvdb_grid_t *n = skin_nvdb_find(&file, names[k]);
        uint64_t bad = 0, inactive = 0, bad_inactive = 0;
        for (uint64_t i = 0; n && i < g.n; ++i) {
            int active = 0;
            const int32_t *c = g.ijk + 3 * i;
            float v = skin_nvdb_value(n, c[0], c[1], c[2], &active);
            bad += !active || v != g.values[i];
            /* six voxels further in: often an inactive voxel of the same leaf, which must
             * read the background as well */
            double r = sqrt((double)c[0] * c[0] + (double)c[1] * c[1] + (double)c[2] * c[2]);
            double in = r > 12.0 ? (r - 6.0) / r : 0.0;
            v = skin_nvdb_value(n, (int32_t)lround(c[0] * in), (int32_t)lround(c[1] * in), (int32_t)lround(c[2] * in),
                                &active);
            inactive += !active;
            bad_inactive += !active && v != g.background && strcmp(names[k], "sdf") != 0;
        }
        SKIN_CHECK(n != NULL && g.found && n->active_voxels == g.n);
        if (!SKIN_CHECK(bad == 0 && bad_inactive == 0))
            SKIN_NOTE("grid '%s': %llu of %llu voxels differ between .vdb and .nvdb, %llu of %llu inactive ones "
                      "are not the background",
                      names[k], (unsigned long long)bad, (unsigned long long)g.n, (unsigned long long)bad_inactive,
                      (unsigned long long)inactive);
        SKIN_CHECK(inactive > 0);
        if (n && strcmp(names[k], "sdf") != 0) /* the centre lies far below every band */
            SKIN_CHECK(skin_nvdb_value(n, 0, 0, 0, NULL) == g.background);
        grid_free(&g);
    }
    skin_nvdb_destroy(&file);
    skin_vdb_set_destroy(&set);
}

static int meta_is(const skin_vdb_set_t *set, const char *key, const char *want)
{
    char buf[1024] = "";
    int ok = set && skin_vdb_set_meta_get_string(set, key, buf, sizeof buf) && strcmp(buf, want) == 0;
    if (!ok)
        SKIN_NOTE("metadata %s = '%s', expected '%s'", key, buf, want);
    return ok;
}

static skin_result_t run_edit(const char *in, const char *out, skin_grid_edit_params_t p,
                              skin_grid_edit_summary_t *s, char *message, size_t size)
{
    skin_context_t ctx = {0};
    ctx.quiet = 1;
    skin_result_t rc = skin_grid_edit_run(&ctx, in, out, &p, s);
    snprintf(message, size, "%s", ctx.message);
    return rc;
}

/* Run an edit of `in` into the test folder's `name` (its path in out); 0 (and a failed
 * check) when it fails. */
static int edit_ok(const char *in, const char *name, skin_grid_edit_params_t p, skin_grid_edit_summary_t *s,
                   char *out, size_t size)
{
    char msg[1024];
    skin_result_t rc = run_edit(in, test_file(name, out, size), p, s, msg, sizeof msg);
    if (!SKIN_CHECK(rc == SKIN_OK))
        SKIN_NOTE("%s: %s", name, msg);
    return rc == SKIN_OK;
}

/* ---------------------------------------------------------------- tan, flush */

/* `edited` holds min(1, F · v) of `base` at every voxel and in the background; the other
 * grids are untouched. */
static void check_scaled(const char *base, const char *edited, const char *name, double factor,
                         const skin_grid_edit_report_t *r, const char *const *others, int other_count)
{
    skin_vdb_set_t *a = read_set(base), *b = read_set(edited);
    grid_copy_t ga = grid_copy(a, name), gb = grid_copy(b, name);
    uint64_t wrong = 0, clamped = 0, changed = 0;
    if (SKIN_CHECK(ga.found && gb.found && ga.n == gb.n && ga.n > 1000) &&
        SKIN_CHECK(memcmp(ga.ijk, gb.ijk, sizeof *ga.ijk * 3 * (size_t)ga.n) == 0)) {
        for (uint64_t i = 0; i < ga.n; ++i) {
            double product = (double)ga.values[i] * factor;
            float want = product > 1.0 ? 1.0f : (float)product;
            clamped += product > 1.0;
            changed += want != ga.values[i];
            wrong += gb.values[i] != want;
        }
    }
    SKIN_CHECK(wrong == 0);
    SKIN_CHECK(r->active_voxels == ga.n && r->clamped == clamped && r->changed == changed && !r->created);
    double bg = (double)ga.background * factor;
    SKIN_CHECK(gb.background == (bg > 1.0 ? 1.0f : (float)bg));
    SKIN_CHECK(r->background_before == ga.background && r->background_after == gb.background);
    SKIN_NOTE("%s x %g: %llu voxels, %llu clamped, background %.4g -> %.4g", name, factor,
              (unsigned long long)ga.n, (unsigned long long)clamped, ga.background, gb.background);
    for (int k = 0; k < other_count; ++k) {
        grid_copy_t oa = grid_copy(a, others[k]), ob = grid_copy(b, others[k]);
        if (!SKIN_CHECK(grids_identical(&oa, &ob)))
            SKIN_NOTE("grid '%s' changed", others[k]);
        grid_free(&oa);
        grid_free(&ob);
    }
    grid_free(&ga);
    grid_free(&gb);
    skin_vdb_set_destroy(&a);
    skin_vdb_set_destroy(&b);
}

static void test_tan_on_grids(void)
{
    char out[2048];
    skin_grid_edit_summary_t s;
    skin_grid_edit_params_t p = {0};
    p.tan_set = 1;
    p.tan = 2.0;
    if (!edit_ok(base_, "tan.vdb", p, &s, out, sizeof out))
        return;
    SKIN_CHECK(s.edit_count == 1 && strcmp(s.edits[0].grid, "melanin") == 0);
    SKIN_CHECK(s.sidecar_from_input);
    const char *others[] = {"sdf", "blend", "hemoglobin"};
    check_scaled(base_, out, "melanin", 2.0, &s.edits[0], others, 3);
    SKIN_CHECK(s.edits[0].clamped > 100); /* the fixture makes --tan 2 clamp */
    const char *all[] = {"sdf", "melanin", "blend", "hemoglobin"};
    check_nvdb(out, all, 4);
    skin_vdb_set_t *set = read_set(out);
    SKIN_CHECK(meta_is(set, "skinvdb_edits", "tan 2"));
    SKIN_CHECK(meta_is(set, "coefficients", coef_)); /* other metadata carried over */
    skin_vdb_set_destroy(&set);
    /* the sidecar names the edit too (skinvdb info on the .nvdb shows it) */
    char nvdb[2048];
    skin_context_t ctx = {0};
    skin_grid_file_t d;
    int found = 0;
    if (SKIN_CHECK(skin_grid_file_describe(&ctx, test_file("tan.nvdb", nvdb, sizeof nvdb), &d) == SKIN_OK)) {
        for (int m = 0; m < d.meta_count; ++m)
            found |= strcmp(d.meta[m].key, "skinvdb_edits") == 0 && strcmp(d.meta[m].value, "tan 2") == 0;
        SKIN_CHECK(d.grid_count == 4 && strcmp(d.grids[0].name, "sdf") == 0); /* voxelize's order */
        skin_grid_file_destroy(&d);
    }
    SKIN_CHECK(found);
    SKIN_CHECK(count_files_with("skinvdb-tmp") == 0);
}

static void test_flush_on_grids(void)
{
    char out[2048];
    skin_grid_edit_summary_t s;
    skin_grid_edit_params_t p = {0};
    p.flush_set = 1;
    p.flush = 2.0;
    if (!edit_ok(base_, "flush.vdb", p, &s, out, sizeof out))
        return;
    const char *others[] = {"sdf", "melanin", "blend"};
    check_scaled(base_, out, "hemoglobin", 2.0, &s.edits[0], others, 3);
    SKIN_CHECK(s.edits[0].clamped > 0);
    const char *all[] = {"hemoglobin", "melanin"};
    check_nvdb(out, all, 2);
    /* a second edit appends to the history */
    char again[2048];
    p.flush = 0.5;
    if (edit_ok(out, "flush2.vdb", p, &s, again, sizeof again)) {
        skin_vdb_set_t *set = read_set(again);
        SKIN_CHECK(meta_is(set, "skinvdb_edits", "flush 2; flush 0.5"));
        skin_vdb_set_destroy(&set);
    }
}

/* Grid edit == texture edit then voxelize, where nothing clamps. */
static void test_tan_grid_equals_texture(void)
{
    const double factor = 1.2;
    char coef[2048], tex_vdb[2048], grid_vdb[2048];
    skin_context_t ctx = {0};
    skin_image_t img = {0};
    int ok = skin_image_read(&ctx, coef_, SKIN_IMAGE_READ_LINEAR, &img) == SKIN_OK &&
             skin_edit_tan(&ctx, &img, factor, NULL) == SKIN_OK &&
             skin_image_write_exr(&ctx, &img, test_file("coef_tan.exr", coef, sizeof coef), NULL) == SKIN_OK;
    skin_image_destroy(&img);
    if (!SKIN_CHECK(ok) || !SKIN_CHECK(voxelize(coef, test_file("tex_tan.vdb", tex_vdb, sizeof tex_vdb))))
        return;
    skin_grid_edit_params_t p = {0};
    p.tan_set = 1;
    p.tan = factor;
    skin_grid_edit_summary_t s;
    if (!edit_ok(base_, "grid_tan.vdb", p, &s, grid_vdb, sizeof grid_vdb))
        return;
    SKIN_CHECK(s.edits[0].clamped == 0 && !s.edits[0].background_clamped);
    skin_vdb_set_t *a = read_set(tex_vdb), *b = read_set(grid_vdb);
    grid_copy_t ga = grid_copy(a, "melanin"), gb = grid_copy(b, "melanin");
    double worst = 0.0;
    if (SKIN_CHECK(ga.found && gb.found && ga.n == gb.n) &&
        SKIN_CHECK(memcmp(ga.ijk, gb.ijk, sizeof *ga.ijk * 3 * (size_t)ga.n) == 0))
        for (uint64_t i = 0; i < ga.n; ++i)
            worst = fmax(worst, fabs((double)ga.values[i] - (double)gb.values[i]));
    SKIN_NOTE("tan %g: grid vs texture-then-voxelize, largest difference %.3g over %llu voxels", factor, worst,
              (unsigned long long)ga.n);
    SKIN_CHECK(worst <= 1e-6);
    SKIN_CHECK_NEAR(ga.background, gb.background, 1e-6);
    grid_free(&ga);
    grid_free(&gb);
    const char *others[] = {"sdf", "blend", "hemoglobin"};
    for (int k = 0; k < 3; ++k) {
        grid_copy_t oa = grid_copy(a, others[k]), ob = grid_copy(b, others[k]);
        SKIN_CHECK(grids_identical(&oa, &ob));
        grid_free(&oa);
        grid_free(&ob);
    }
    skin_vdb_set_destroy(&a);
    skin_vdb_set_destroy(&b);
}

/* ---------------------------------------------------------------- oxygenation, thickness */

/* Grid `name` of the file holds `value` at exactly the active voxels of grid `like`, and
 * as its background. */
static void check_constant_grid(const char *path, const char *name, const char *like, float value)
{
    skin_vdb_set_t *set = read_set(path);
    grid_copy_t g = grid_copy(set, name), model = grid_copy(set, like);
    uint64_t wrong = 0;
    if (SKIN_CHECK(g.found && model.found && g.n == model.n) &&
        SKIN_CHECK(memcmp(g.ijk, model.ijk, sizeof *g.ijk * 3 * (size_t)g.n) == 0))
        for (uint64_t i = 0; i < g.n; ++i)
            wrong += g.values[i] != value;
    SKIN_CHECK(wrong == 0 && g.background == value);
    grid_free(&g);
    grid_free(&model);
    skin_vdb_set_destroy(&set);
}

static void test_oxygenation_grid(void)
{
    char out[2048], again[2048];
    skin_grid_edit_summary_t s;
    skin_grid_edit_params_t p = {0};
    p.oxygenation_set = 1;
    p.oxygenation = 0.6;
    if (!edit_ok(base_, "oxy.vdb", p, &s, out, sizeof out))
        return;
    SKIN_CHECK(s.edits[0].created);
    check_constant_grid(out, "oxygenation", "hemoglobin", 0.6f);
    const char *all[] = {"oxygenation", "hemoglobin"};
    check_nvdb(out, all, 2);
    /* an existing grid is overwritten */
    p.oxygenation = 0.8;
    if (edit_ok(out, "oxy2.vdb", p, &s, again, sizeof again)) {
        SKIN_CHECK(!s.edits[0].created && s.edits[0].changed == s.edits[0].active_voxels);
        SKIN_CHECK(s.edits[0].background_before == 0.6f && s.edits[0].background_after == 0.8f);
        skin_vdb_set_t *set = read_set(again);
        SKIN_CHECK(meta_is(set, "skinvdb_edits", "oxygenation 0.6; oxygenation 0.8"));
        SKIN_CHECK(skin_vdb_set_grid_count(set) == 5);
        skin_vdb_set_destroy(&set);
    }
}

static void test_thickness_grid(void)
{
    char out[2048], deep[2048], msg[1024];
    skin_grid_edit_summary_t s;
    skin_grid_edit_params_t p = {0};
    p.thickness_set = 1;
    p.thickness_mm = 0.2;
    if (!edit_ok(base_, "thick.vdb", p, &s, out, sizeof out))
        return;
    /* the band reaches t + 3 voxels inside, less under a voxel: 1.3 mm at most */
    SKIN_NOTE("sdf band reach %.4g mm", s.sdf_reach_mm);
    SKIN_CHECK(s.sdf_reach_mm > 0.9 && s.sdf_reach_mm <= 1.3 + 1e-6);
    SKIN_CHECK(s.edits[0].created);
    check_constant_grid(out, "thickness", "sdf", 0.2f);
    skin_vdb_set_t *set = read_set(out);
    double t = 0.0;
    SKIN_CHECK(skin_vdb_set_meta_get_double(set, "thickness_mm", &t) && t == 0.2);
    SKIN_CHECK(meta_is(set, "skinvdb_edits", "thickness-mm 0.2"));
    skin_vdb_set_destroy(&set);
    const char *all[] = {"thickness", "melanin"};
    check_nvdb(out, all, 2);
    /* deeper than the band covers: refused, nothing written */
    p.thickness_mm = 1.5;
    skin_result_t rc = run_edit(base_, test_file("thick_deep.vdb", deep, sizeof deep), p, &s, msg, sizeof msg);
    SKIN_CHECK(rc == SKIN_ERR_BAD_VALUE);
    SKIN_CHECK(strstr(msg, "sdf band reaches") != NULL && strstr(msg, "voxelize again") != NULL);
    SKIN_CHECK(!file_exists(deep));
    SKIN_CHECK(count_files_with("thick_deep") == 0);
}

/* ---------------------------------------------------------------- bad inputs */

static void expect_refusal(const char *in, const char *out_name, skin_grid_edit_params_t p, skin_result_t code,
                           const char *fragment)
{
    char out[2048], msg[1024];
    skin_grid_edit_summary_t s;
    skin_result_t rc = run_edit(in, test_file(out_name, out, sizeof out), p, &s, msg, sizeof msg);
    if (!SKIN_CHECK(rc == code && strstr(msg, fragment) != NULL))
        SKIN_NOTE("%s: rc %d, '%s' (expected '%s')", out_name, (int)rc, msg, fragment);
    SKIN_CHECK(strchr(msg, '\n') == NULL);
    SKIN_CHECK(!file_exists(out));
}

static void test_bad_inputs(void)
{
    skin_grid_edit_params_t tan = {0};
    tan.tan_set = 1;
    tan.tan = 2.0;
    char truncated[2048], nvdb[2048], missing[2048];
    test_file("truncated.vdb", truncated, sizeof truncated);
    FILE *src = fopen(base_, "rb"), *dst = fopen(truncated, "wb");
    char buf[4096];
    size_t n = src ? fread(buf, 1, sizeof buf, src) : 0;
    if (dst)
        fwrite(buf, 1, n / 2, dst);
    if (src)
        fclose(src);
    if (dst)
        fclose(dst);
    expect_refusal(truncated, "e1.vdb", tan, SKIN_ERR_BAD_INPUT, "truncated.vdb");
    expect_refusal(test_file("base.nvdb", nvdb, sizeof nvdb), "e2.vdb", tan, SKIN_ERR_BAD_INPUT, "edit the .vdb");
    expect_refusal(test_file("missing.vdb", missing, sizeof missing), "e3.vdb", tan, SKIN_ERR_NOT_FOUND, "missing.vdb");
    expect_refusal(coef_, "e4.vdb", tan, SKIN_ERR_BAD_INPUT, "coef.exr"); /* not an OpenVDB file */
    expect_refusal(base_, "e5.exr", tan, SKIN_ERR_USAGE, ".vdb");
    skin_grid_edit_params_t none = {0};
    expect_refusal(base_, "e6.vdb", none, SKIN_ERR_USAGE, "no edit");
    skin_grid_edit_params_t negative = tan;
    negative.tan = -1.0;
    expect_refusal(base_, "e7.vdb", negative, SKIN_ERR_BAD_VALUE, "--tan");
    skin_grid_edit_params_t oxy = {0};
    oxy.oxygenation_set = 1;
    oxy.oxygenation = 1.5;
    expect_refusal(base_, "e8.vdb", oxy, SKIN_ERR_BAD_VALUE, "--oxygenation");
    SKIN_CHECK(count_files_with("skinvdb-tmp") == 0);
}

int main(void)
{
    test_dir_init("test_grid_edit");
    SKIN_CHECK(write_sphere(test_file("sphere.obj", mesh_, sizeof mesh_)));
    SKIN_CHECK(write_texture(test_file("coef.exr", coef_, sizeof coef_)));
    if (SKIN_CHECK(voxelize(coef_, test_file("base.vdb", base_, sizeof base_)))) {
        SKIN_RUN(test_tan_on_grids);
        SKIN_RUN(test_flush_on_grids);
        SKIN_RUN(test_tan_grid_equals_texture);
        SKIN_RUN(test_oxygenation_grid);
        SKIN_RUN(test_thickness_grid);
        SKIN_RUN(test_bad_inputs);
    }
    test_dir_remove();
    return skin_test_finish();
}
