/*
 * test_mesh.c — skin meshes (include/skin/mesh.h): loading through OpenMesh, welding
 * at UV seams, watertightness, orientation, normals, the inner offset surface, the
 * per-sample UV helpers, and every broken file a user can bring.
 *
 * Geometry that cannot lie: a UV sphere written the way exporters write it (every
 * pole and seam vertex split per UV, quads in the middle bands) must weld to exactly
 * nlon (nlat - 1) + 2 vertices, be closed with Euler characteristic 2, face outwards,
 * and its offset vertices must sit at radius r - t. Files are written to a private
 * folder under $SKIN_TEST_TMP (else /tmp) and removed at the end. The bundled head,
 * scenes/head/head.obj (harness.h skin_test_head_file), is measured (without it the test
 * reports "Skipped"; under CI it fails).
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "harness.h"
#include "skin/mesh.h"

/* ---------------------------------------------------------------- files */

typedef struct test_dir {
    char path[1024];
} test_dir_t;

static test_dir_t test_dir_;

static void test_dir_init(void)
{
    const char *base = getenv("SKIN_TEST_TMP");
    if (!base || !base[0])
        base = "/tmp";
    mkdir(base, 0755);
    snprintf(test_dir_.path, sizeof test_dir_.path, "%s/test_mesh.%ld", base, (long)getpid());
    mkdir(test_dir_.path, 0755);
}

static const char *test_file(const char *name, char *out, size_t size)
{
    snprintf(out, size, "%s/%s", test_dir_.path, name);
    return out;
}

static void test_write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "wb");
    if (f) {
        fputs(text, f);
        fclose(f);
    }
}

/* ---------------------------------------------------------------- the UV sphere generator */

enum { SPHERE_NLAT = 24, SPHERE_NLON = 48 };
#define SPHERE_R 1.5
#define TEST_PI 3.14159265358979323846

typedef enum sphere_variant {
    SPHERE_CLOSED = 0,
    SPHERE_OPEN,         /* no north cap: nlon boundary edges */
    SPHERE_NO_UV,        /* positions only */
    SPHERE_NAN,          /* one vertex is "nan" */
    SPHERE_INWARD,       /* every face reversed */
    SPHERE_MIXED,        /* every 7th face reversed (OpenMesh splits those, welding rejoins) */
    SPHERE_FIN,          /* one extra triangle on an existing edge: non-manifold */
    SPHERE_REPAIRS       /* plus a zero-area triangle on a new vertex and a face naming a vertex twice */
} sphere_variant_t;

/* Vertices of the file, in order: nlon north poles, (nlat-1) rows of nlon+1, nlon south poles. */
static uint32_t sphere_north(int j) { return (uint32_t)j; }
static uint32_t sphere_row(int i, int j) { return SPHERE_NLON + (uint32_t)(i - 1) * (SPHERE_NLON + 1) + (uint32_t)j; }
static uint32_t sphere_south(int j) { return sphere_row(SPHERE_NLAT, 0) + (uint32_t)j; }
static uint32_t sphere_file_vertices(void) { return sphere_south(SPHERE_NLON); }

static void sphere_vertex(int i, int j, double *p, double *uv)
{
    double theta = TEST_PI * i / SPHERE_NLAT, phi = 2.0 * TEST_PI * j / SPHERE_NLON;
    p[0] = SPHERE_R * sin(theta) * cos(phi);
    p[1] = SPHERE_R * sin(theta) * sin(phi);
    p[2] = SPHERE_R * cos(theta);
    uv[0] = (double)j / SPHERE_NLON;
    uv[1] = 1.0 - (double)i / SPHERE_NLAT;
}

/* All vertices (and texture coordinates, same index) in file order. */
static void sphere_vertices(double *p, double *uv)
{
    for (int j = 0; j < SPHERE_NLON; j++) {
        uint32_t n = sphere_north(j), s = sphere_south(j);
        p[3 * n] = p[3 * n + 1] = p[3 * s] = p[3 * s + 1] = 0.0;
        p[3 * n + 2] = SPHERE_R;
        p[3 * s + 2] = -SPHERE_R;
        uv[2 * n] = uv[2 * s] = (j + 0.5) / SPHERE_NLON;
        uv[2 * n + 1] = 1.0;
        uv[2 * s + 1] = 0.0;
    }
    for (int i = 1; i < SPHERE_NLAT; i++)
        for (int j = 0; j <= SPHERE_NLON; j++)
            sphere_vertex(i, j, p + 3 * sphere_row(i, j), uv + 2 * sphere_row(i, j));
}

/* Polygons, 0-based, counter-clockwise from outside: caps are triangles, bands quads. Returns count. */
static int sphere_faces(uint32_t (*face)[4], int *sides)
{
    int n = 0;
    for (int i = 0; i < SPHERE_NLAT; i++)
        for (int j = 0; j < SPHERE_NLON; j++) {
            if (i == 0) {
                face[n][0] = sphere_north(j), face[n][1] = sphere_row(1, j), face[n][2] = sphere_row(1, j + 1);
                sides[n++] = 3;
            } else if (i == SPHERE_NLAT - 1) {
                face[n][0] = sphere_row(i, j), face[n][1] = sphere_south(j), face[n][2] = sphere_row(i, j + 1);
                sides[n++] = 3;
            } else {
                face[n][0] = sphere_row(i, j), face[n][1] = sphere_row(i + 1, j);
                face[n][2] = sphere_row(i + 1, j + 1), face[n][3] = sphere_row(i, j + 1);
                sides[n++] = 4;
            }
        }
    return n;
}

static int sphere_face_count(void) { return SPHERE_NLAT * SPHERE_NLON; }
static uint32_t sphere_welded_vertices(void) { return SPHERE_NLON * (SPHERE_NLAT - 1) + 2; }
static uint32_t sphere_triangles(void) { return 2 * SPHERE_NLON * (SPHERE_NLAT - 1); }

static void sphere_write_face(FILE *f, const uint32_t *v, int sides, int reverse, int uvs)
{
    fputc('f', f);
    for (int k = 0; k < sides; k++) {
        uint32_t i = v[reverse ? sides - 1 - k : k] + 1;
        if (uvs)
            fprintf(f, " %u/%u", i, i);
        else
            fprintf(f, " %u", i);
    }
    fputc('\n', f);
}

static void sphere_write_obj(const char *path, sphere_variant_t variant)
{
    uint32_t nv = sphere_file_vertices();
    double *p = malloc(3 * sizeof *p * nv), *uv = malloc(2 * sizeof *uv * nv);
    uint32_t(*face)[4] = malloc(sizeof *face * (size_t)sphere_face_count());
    int *sides = malloc(sizeof *sides * (size_t)sphere_face_count());
    FILE *f = fopen(path, "wb");
    if (!p || !uv || !face || !sides || !f) {
        SKIN_CHECK(!"cannot write the test sphere");
        goto done;
    }
    int uvs = variant != SPHERE_NO_UV;
    sphere_vertices(p, uv);
    fprintf(f, "# UV sphere r=%g, %d x %d, split at the seam and the poles\n", SPHERE_R, SPHERE_NLAT, SPHERE_NLON);
    for (uint32_t v = 0; v < nv; v++) {
        if (variant == SPHERE_NAN && v == sphere_row(5, 7))
            fprintf(f, "v nan %.9g %.9g\n", p[3 * v + 1], p[3 * v + 2]);
        else
            fprintf(f, "v %.9g %.9g %.9g\n", p[3 * v], p[3 * v + 1], p[3 * v + 2]);
    }
    for (uint32_t v = 0; uvs && v < nv; v++)
        fprintf(f, "vt %.9g %.9g\n", uv[2 * v], uv[2 * v + 1]);
    int nf = sphere_face_count();
    sphere_faces(face, sides);
    for (int i = 0; i < nf; i++) {
        if (variant == SPHERE_OPEN && i < SPHERE_NLON)
            continue;
        int reverse = variant == SPHERE_INWARD || (variant == SPHERE_MIXED && i % 7 == 3);
        sphere_write_face(f, face[i], sides[i], reverse, uvs);
    }
    if (variant == SPHERE_FIN) { /* a triangle hanging off the edge row(5,0)-row(6,0) */
        fprintf(f, "v %.9g 0 %.9g\nvt 0.5 0.5\n", 3.0 * SPHERE_R, 0.0);
        fprintf(f, "f %u/%u %u/%u %u/%u\n", sphere_row(5, 0) + 1, sphere_row(5, 0) + 1, sphere_row(6, 0) + 1,
                sphere_row(6, 0) + 1, nv + 1, nv + 1);
    }
    if (variant == SPHERE_REPAIRS) { /* midpoint of an edge: a zero-area triangle; and a repeated vertex */
        uint32_t a = sphere_row(8, 3), b = sphere_row(8, 4);
        fprintf(f, "v %.9g %.9g %.9g\nvt 0.5 0.5\n", 0.5 * (p[3 * a] + p[3 * b]), 0.5 * (p[3 * a + 1] + p[3 * b + 1]),
                0.5 * (p[3 * a + 2] + p[3 * b + 2]));
        fprintf(f, "f %u/%u %u/%u %u/%u\n", a + 1, a + 1, nv + 1, nv + 1, b + 1, b + 1);
        fprintf(f, "f %u/%u %u/%u %u/%u\n", a + 1, a + 1, a + 1, a + 1, b + 1, b + 1);
    }
done:
    if (f)
        fclose(f);
    free(p);
    free(uv);
    free(face);
    free(sides);
}

/* The same sphere as PLY (ascii or binary little-endian) or STOFF, with per-vertex u, v. */
static void sphere_write_other(const char *path, const char *format, int nan_vertex)
{
    uint32_t nv = sphere_file_vertices();
    double *p = malloc(3 * sizeof *p * nv), *uv = malloc(2 * sizeof *uv * nv);
    uint32_t(*face)[4] = malloc(sizeof *face * (size_t)sphere_face_count());
    int *sides = malloc(sizeof *sides * (size_t)sphere_face_count());
    FILE *f = fopen(path, "wb");
    if (!p || !uv || !face || !sides || !f) {
        SKIN_CHECK(!"cannot write the test sphere");
        goto done;
    }
    sphere_vertices(p, uv);
    int nf = sphere_face_count();
    sphere_faces(face, sides);
    int binary = strcmp(format, "binary_little_endian") == 0;
    if (strcmp(format, "off") == 0)
        fprintf(f, "STOFF\n%u %d 0\n", nv, nf);
    else
        fprintf(f, "ply\nformat %s 1.0\nelement vertex %u\nproperty float x\nproperty float y\nproperty float z\n"
                   "property float u\nproperty float v\nelement face %d\nproperty list uchar int vertex_indices\n"
                   "end_header\n", format, nv, nf);
    for (uint32_t v = 0; v < nv; v++) {
        float x[5] = {(float)p[3 * v], (float)p[3 * v + 1], (float)p[3 * v + 2], (float)uv[2 * v],
                      (float)uv[2 * v + 1]};
        if (nan_vertex && v == sphere_row(3, 2))
            x[1] = NAN;
        if (binary)
            fwrite(x, sizeof x[0], 5, f);
        else
            fprintf(f, "%.9g %.9g %.9g %.9g %.9g\n", x[0], x[1], x[2], x[3], x[4]);
    }
    for (int i = 0; i < nf; i++) {
        if (binary) {
            unsigned char n = (unsigned char)sides[i];
            int32_t idx[4] = {(int32_t)face[i][0], (int32_t)face[i][1], (int32_t)face[i][2], (int32_t)face[i][3]};
            fwrite(&n, 1, 1, f);
            fwrite(idx, sizeof idx[0], (size_t)sides[i], f);
        } else {
            fprintf(f, "%d", sides[i]);
            for (int k = 0; k < sides[i]; k++)
                fprintf(f, " %u", face[i][k]);
            fputc('\n', f);
        }
    }
done:
    if (f)
        fclose(f);
    free(p);
    free(uv);
    free(face);
    free(sides);
}

/* ---------------------------------------------------------------- measures of a mesh */

static skin_context_t test_context(void)
{
    skin_context_t ctx;
    memset(&ctx, 0, sizeof ctx);
    ctx.quiet = 1;
    return ctx;
}

/* Six times the signed volume, about the origin. */
static double mesh_six_volume(const skin_mesh_t *m)
{
    double sum = 0.0;
    for (uint32_t t = 0; t < m->triangle_count; t++) {
        skin_vec3_t a = m->positions[m->triangles[3 * t]], b = m->positions[m->triangles[3 * t + 1]],
                    c = m->positions[m->triangles[3 * t + 2]];
        sum += skin_vec3_dot(a, skin_vec3_cross(b, c));
    }
    return sum;
}

/* Smallest and largest |p| over the vertices, and the largest angle (rad) between a normal and p. */
static void mesh_radial_stats(const skin_mesh_t *m, double *rmin, double *rmax, double *max_angle)
{
    *rmin = INFINITY, *rmax = 0.0, *max_angle = 0.0;
    for (uint32_t v = 0; v < m->vertex_count; v++) {
        skin_vec3_t p = m->positions[v];
        double r = skin_vec3_length(p);
        double c = skin_vec3_dot(m->normals[v], p) / r;
        double angle = acos(c > 1.0 ? 1.0 : c);
        *rmin = r < *rmin ? r : *rmin;
        *rmax = r > *rmax ? r : *rmax;
        *max_angle = angle > *max_angle ? angle : *max_angle;
    }
}

/* Whether every normal is unit length. */
static int mesh_normals_unit(const skin_mesh_t *m)
{
    for (uint32_t v = 0; v < m->vertex_count; v++)
        if (fabs(skin_vec3_length(m->normals[v]) - 1.0) > 1e-5)
            return 0;
    return 1;
}

/* The checks every well-formed sphere passes, whatever file it came from. */
static void check_sphere(const skin_mesh_t *m, const skin_mesh_report_t *r)
{
    SKIN_CHECK(m->vertex_count == sphere_welded_vertices());
    SKIN_CHECK(m->triangle_count == sphere_triangles());
    SKIN_CHECK(r->file_vertices == sphere_file_vertices());
    SKIN_CHECK(r->merged_vertices == sphere_file_vertices() - sphere_welded_vertices());
    SKIN_CHECK(m->boundary_edges == 0 && m->nonmanifold_edges == 0);
    /* Euler characteristic of a sphere: V - E + F = 2 with E = 3F/2 on a closed mesh */
    SKIN_CHECK((int64_t)m->vertex_count - 3 * (int64_t)m->triangle_count / 2 + (int64_t)m->triangle_count == 2);
    SKIN_CHECK(r->shells == 1);
    SKIN_CHECK(r->degenerate_triangles == 0 && r->unused_vertices == 0 && r->dropped_faces == 0);
    SKIN_CHECK(mesh_six_volume(m) > 0.0);
    /* the polyhedron's volume is a little under the sphere's 4/3 pi r^3 */
    double volume = mesh_six_volume(m) / 6.0, sphere = 4.0 / 3.0 * TEST_PI * pow(SPHERE_R, 3);
    SKIN_CHECK(volume < sphere && volume > 0.98 * sphere);
    SKIN_CHECK(mesh_normals_unit(m));
    double rmin, rmax, angle;
    mesh_radial_stats(m, &rmin, &rmax, &angle);
    SKIN_CHECK_NEAR(rmin, SPHERE_R, 1e-6);
    SKIN_CHECK_NEAR(rmax, SPHERE_R, 1e-6);
    SKIN_CHECK(angle < 0.01); /* outward, close to radial (angle weights: 0.0027 rad here) */
    SKIN_CHECK_NEAR(m->bbox_min.z, -SPHERE_R, 1e-6);
    SKIN_CHECK_NEAR(m->bbox_max.z, SPHERE_R, 1e-6);
    SKIN_CHECK_NEAR(m->bbox_max.x, SPHERE_R, 1e-6);
}

/* ---------------------------------------------------------------- tests: loading good files */

static void test_sphere_obj_welds_and_closes(void)
{
    char path[1200];
    skin_context_t ctx = test_context();
    skin_mesh_t m;
    skin_mesh_report_t r;
    sphere_write_obj(test_file("sphere.obj", path, sizeof path), SPHERE_CLOSED);
    skin_result_t rc = skin_mesh_load(&ctx, path, SKIN_MESH_DEFAULT, &m, &r);
    if (SKIN_CHECK(rc == SKIN_OK)) {
        check_sphere(&m, &r);
        SKIN_CHECK(m.has_uvs);
        SKIN_CHECK(r.flipped_triangles == 0 && r.flipped_shells == 0);
        SKIN_CHECK(r.file_triangles == sphere_triangles()); /* quads fan-split into two */
        SKIN_CHECK(skin_mesh_check_closed(&ctx, path, &m, 0) == SKIN_OK);
        char line[512];
        SKIN_CHECK(skin_mesh_report_format(&r, path, line, sizeof line) == 0 && line[0] == '\0');
        SKIN_NOTE("sphere %dx%d: %u file vertices welded to %u (tolerance %.2g), %u triangles, %.1f ms", SPHERE_NLAT,
                  SPHERE_NLON, r.file_vertices, m.vertex_count, r.weld_tolerance, m.triangle_count, 1e3 * r.seconds);
    } else {
        SKIN_NOTE("%s", ctx.message);
    }
    skin_mesh_destroy(&m);
    SKIN_CHECK(m.positions == NULL && m.vertex_count == 0);
    skin_mesh_destroy(&m); /* twice, and NULL, are fine */
    skin_mesh_destroy(NULL);
}

/* A seam vertex (u = 0 on one side, u = 1 on the other) is one welded vertex with both UVs on its corners. */
static void test_seam_keeps_both_uvs(void)
{
    char path[1200];
    skin_context_t ctx = test_context();
    skin_mesh_t m;
    sphere_write_obj(test_file("sphere_seam.obj", path, sizeof path), SPHERE_CLOSED);
    if (!SKIN_CHECK(skin_mesh_load(&ctx, path, SKIN_MESH_DEFAULT, &m, NULL) == SKIN_OK))
        return;
    int rows_checked = 0;
    for (int i = 1; i < SPHERE_NLAT; i++) {
        double p[3], uv[2];
        sphere_vertex(i, 0, p, uv);
        uint32_t found = UINT32_MAX, matches = 0;
        for (uint32_t v = 0; v < m.vertex_count; v++) {
            skin_vec3_t d = skin_vec3_sub(m.positions[v], skin_vec3((float)p[0], (float)p[1], (float)p[2]));
            if (skin_vec3_length(d) < 1e-6f)
                found = v, matches++;
        }
        int has_u0 = 0, has_u1 = 0, corners = 0;
        for (uint32_t c = 0; found != UINT32_MAX && c < 3 * m.triangle_count; c++) {
            if (m.triangles[c] != found)
                continue;
            corners++;
            has_u0 |= fabsf(m.uvs[c].u) < 1e-6f;
            has_u1 |= fabsf(m.uvs[c].u - 1.0f) < 1e-6f;
            SKIN_CHECK_NEAR(m.uvs[c].v, uv[1], 1e-6);
        }
        rows_checked += matches == 1 && has_u0 && has_u1 && corners >= 3;
    }
    SKIN_CHECK(rows_checked == SPHERE_NLAT - 1);
    /* pole: one welded vertex whose corners carry nlon different u values */
    uint32_t pole = UINT32_MAX;
    for (uint32_t v = 0; v < m.vertex_count; v++)
        if (m.positions[v].z == (float)SPHERE_R)
            pole = v;
    int pole_corners = 0;
    for (uint32_t c = 0; pole != UINT32_MAX && c < 3 * m.triangle_count; c++)
        pole_corners += m.triangles[c] == pole;
    SKIN_CHECK(pole_corners == SPHERE_NLON);
    skin_mesh_destroy(&m);
}

/* The inner surface: radius r - t, same topology and UVs, closed, outward, no folds. */
static void test_offset_sphere(void)
{
    char path[1200];
    skin_context_t ctx = test_context();
    skin_mesh_t m, inner;
    sphere_write_obj(test_file("sphere_offset.obj", path, sizeof path), SPHERE_CLOSED);
    if (!SKIN_CHECK(skin_mesh_load(&ctx, path, SKIN_MESH_DEFAULT, &m, NULL) == SKIN_OK))
        return;
    const float t = 0.01f; /* 1/150 of the radius, like 0.1 mm of epidermis on a 15 mm curvature */
    uint32_t folded = 99;
    if (SKIN_CHECK(skin_mesh_offset(&ctx, &m, t, &inner, &folded) == SKIN_OK)) {
        double rmin, rmax, angle, rmin0, rmax0, angle0;
        mesh_radial_stats(&m, &rmin0, &rmax0, &angle0);
        mesh_radial_stats(&inner, &rmin, &rmax, &angle);
        /* |p - t n| = r - t cos(a) + O(t^2 a^2 / r): with a the normal's tilt from radial, below t a^2 */
        double tol = 4e-7 * SPHERE_R + t * angle0 * angle0;
        SKIN_NOTE("offset by t=%g: radius in [%.9f, %.9f], expected %.9f (normal tilt %.2g rad, tol %.2g)", t, rmin,
                  rmax, SPHERE_R - t, angle0, tol);
        SKIN_CHECK_NEAR(rmin, SPHERE_R - t, tol);
        SKIN_CHECK_NEAR(rmax, SPHERE_R - t, tol);
        SKIN_CHECK(folded == 0);
        SKIN_CHECK(inner.vertex_count == m.vertex_count && inner.triangle_count == m.triangle_count);
        SKIN_CHECK(memcmp(inner.triangles, m.triangles, 3 * sizeof *m.triangles * m.triangle_count) == 0);
        SKIN_CHECK(memcmp(inner.uvs, m.uvs, 3 * sizeof *m.uvs * m.triangle_count) == 0);
        SKIN_CHECK(inner.boundary_edges == 0 && inner.nonmanifold_edges == 0);
        SKIN_CHECK(skin_mesh_check_closed(&ctx, "inner", &inner, 0) == SKIN_OK);
        SKIN_CHECK(mesh_normals_unit(&inner) && angle < 0.02);
        SKIN_CHECK(mesh_six_volume(&inner) > 0.0 && mesh_six_volume(&inner) < mesh_six_volume(&m));
        /* volume ratio of the two polyhedra: ((r - t) / r)^3 to first order */
        SKIN_CHECK_REL(mesh_six_volume(&inner) / mesh_six_volume(&m), pow((SPHERE_R - t) / SPHERE_R, 3), 1e-4);
        SKIN_CHECK_NEAR(inner.bbox_max.z, SPHERE_R - t, 1e-6);
        /* every vertex moved by exactly t along its normal */
        double worst = 0.0;
        for (uint32_t v = 0; v < m.vertex_count; v++) {
            skin_vec3_t moved = skin_vec3_sub(m.positions[v], inner.positions[v]);
            double err = fabs(skin_vec3_dot(moved, m.normals[v]) - t) +
                         skin_vec3_length(skin_vec3_madd(moved, m.normals[v], -t));
            worst = err > worst ? err : worst;
        }
        SKIN_CHECK(worst < 1e-6);
    }
    skin_mesh_destroy(&inner);
    /* an offset larger than the radius turns the surface inside out: folds are counted */
    if (SKIN_CHECK(skin_mesh_offset(&ctx, &m, 2.0f * (float)SPHERE_R, &inner, &folded) == SKIN_OK))
        SKIN_CHECK(folded == m.triangle_count);
    skin_mesh_destroy(&inner);
    SKIN_CHECK(skin_mesh_offset(&ctx, &m, NAN, &inner, NULL) == SKIN_ERR_BAD_VALUE);
    SKIN_CHECK(inner.positions == NULL);
    skin_mesh_destroy(&m);
}

static void test_ply_and_off_load(void)
{
    const char *formats[3] = {"ascii", "binary_little_endian", "off"};
    const char *names[3] = {"sphere_ascii.ply", "sphere_binary.ply", "sphere.off"};
    for (int k = 0; k < 3; k++) {
        char path[1200];
        skin_context_t ctx = test_context();
        skin_mesh_t m;
        skin_mesh_report_t r;
        sphere_write_other(test_file(names[k], path, sizeof path), formats[k], 0);
        skin_result_t rc = skin_mesh_load(&ctx, path, SKIN_MESH_DEFAULT, &m, &r);
        if (SKIN_CHECK(rc == SKIN_OK)) {
            check_sphere(&m, &r);
            SKIN_CHECK(m.has_uvs);
            /* per-vertex UVs split at the seam in the file stay split on the corners: u = 1 only on the seam */
            int u1 = 0, u1_off_seam = 0;
            for (uint32_t c = 0; c < 3 * m.triangle_count; c++)
                if (m.uvs[c].u == 1.0f) {
                    skin_vec3_t q = m.positions[m.triangles[c]];
                    u1++;
                    u1_off_seam += !(fabsf(q.y) < 1e-6f && q.x > 0.0f);
                }
            SKIN_CHECK(u1 >= 2 * (SPHERE_NLAT - 1) && u1_off_seam == 0);
        } else {
            SKIN_NOTE("%s: %s", formats[k], ctx.message);
        }
        skin_mesh_destroy(&m);
    }
}

/* A file listed inside out is reversed with a stated repair; a few reversed faces are made consistent. */
static void test_orientation_repairs(void)
{
    char path[1200], line[512];
    skin_context_t ctx = test_context();
    skin_mesh_t m;
    skin_mesh_report_t r;
    sphere_write_obj(test_file("sphere_inward.obj", path, sizeof path), SPHERE_INWARD);
    if (SKIN_CHECK(skin_mesh_load(&ctx, path, SKIN_MESH_DEFAULT, &m, &r) == SKIN_OK)) {
        check_sphere(&m, &r);
        SKIN_CHECK(r.flipped_shells == 1 && r.flipped_triangles == sphere_triangles());
        SKIN_CHECK(skin_mesh_report_format(&r, "in.obj", line, sizeof line) == 1);
        SKIN_CHECK(strstr(line, "in.obj: repaired: reversed") == line);
        SKIN_NOTE("%s", line);
    }
    skin_mesh_destroy(&m);
    sphere_write_obj(test_file("sphere_mixed.obj", path, sizeof path), SPHERE_MIXED);
    if (SKIN_CHECK(skin_mesh_load(&ctx, path, SKIN_MESH_DEFAULT, &m, &r) == SKIN_OK)) {
        check_sphere(&m, &r);
        uint32_t reversed = 0; /* faces with i % 7 == 3 were written reversed; quads are two triangles */
        for (int i = 3; i < sphere_face_count(); i += 7)
            reversed += (i < SPHERE_NLON || i >= SPHERE_NLON * (SPHERE_NLAT - 1)) ? 1 : 2;
        SKIN_CHECK(r.flipped_shells == 0 && r.flipped_triangles == reversed);
    }
    skin_mesh_destroy(&m);
}

/* Zero-area triangles and faces that name a vertex twice are dropped with a stated repair. */
static void test_degenerate_repairs(void)
{
    char path[1200], line[512];
    skin_context_t ctx = test_context();
    skin_mesh_t m;
    skin_mesh_report_t r;
    sphere_write_obj(test_file("sphere_repairs.obj", path, sizeof path), SPHERE_REPAIRS);
    if (SKIN_CHECK(skin_mesh_load(&ctx, path, SKIN_MESH_DEFAULT, &m, &r) == SKIN_OK)) {
        SKIN_CHECK(m.vertex_count == sphere_welded_vertices() && m.triangle_count == sphere_triangles());
        SKIN_CHECK(r.dropped_faces == 1 && r.degenerate_triangles == 1 && r.unused_vertices == 1);
        SKIN_CHECK(m.boundary_edges == 0 && m.nonmanifold_edges == 0);
        SKIN_CHECK(skin_mesh_report_format(&r, "s.obj", line, sizeof line) == 3);
        SKIN_CHECK(strstr(line, "dropped 1 faces with a repeated vertex or under 3 vertices") != NULL);
        SKIN_CHECK(strstr(line, "dropped 1 zero-area triangles") != NULL);
        SKIN_CHECK(strstr(line, "removed 1 unused vertices") != NULL);
        SKIN_NOTE("%s", line);
        char tiny[16];
        skin_mesh_report_format(&r, "s.obj", tiny, sizeof tiny); /* truncates, never overruns */
        SKIN_CHECK(strlen(tiny) == sizeof tiny - 1);
    } else {
        SKIN_NOTE("%s", ctx.message);
    }
    skin_mesh_destroy(&m);
}

/* ---------------------------------------------------------------- tests: watertightness */

static void test_open_and_nonmanifold(void)
{
    char path[1200];
    skin_context_t ctx = test_context();
    skin_mesh_t m;
    skin_mesh_report_t r;
    sphere_write_obj(test_file("sphere_open.obj", path, sizeof path), SPHERE_OPEN);
    if (SKIN_CHECK(skin_mesh_load(&ctx, path, SKIN_MESH_DEFAULT, &m, &r) == SKIN_OK)) {
        SKIN_CHECK(m.boundary_edges == SPHERE_NLON && m.nonmanifold_edges == 0);
        SKIN_CHECK(r.unused_vertices == 1); /* the welded north pole */
        SKIN_CHECK(mesh_six_volume(&m) > 0.0 && r.flipped_triangles == 0);
        SKIN_CHECK(skin_mesh_check_closed(&ctx, path, &m, 0) == SKIN_ERR_BAD_INPUT);
        char want[1400];
        snprintf(want, sizeof want, "%s: not closed: %d boundary edges, 0 non-manifold edges (use --allow-open", path,
                 SPHERE_NLON);
        SKIN_CHECK(strncmp(ctx.message, want, strlen(want)) == 0);
        SKIN_NOTE("%s", ctx.message);
        SKIN_CHECK(skin_mesh_check_closed(&ctx, path, &m, 1) == SKIN_OK);
    }
    skin_mesh_destroy(&m);
    sphere_write_obj(test_file("sphere_fin.obj", path, sizeof path), SPHERE_FIN);
    if (SKIN_CHECK(skin_mesh_load(&ctx, path, SKIN_MESH_DEFAULT, &m, &r) == SKIN_OK)) {
        SKIN_CHECK(m.nonmanifold_edges == 1 && m.boundary_edges == 2);
        SKIN_CHECK(m.vertex_count == sphere_welded_vertices() + 1);
        SKIN_CHECK(skin_mesh_check_closed(&ctx, path, &m, 0) == SKIN_ERR_BAD_INPUT);
        SKIN_CHECK(strstr(ctx.message, "not closed: 2 boundary edges, 1 non-manifold edges") != NULL);
    }
    skin_mesh_destroy(&m);
}

/* ---------------------------------------------------------------- tests: bad input */

/* Load must fail with `code` and a message that starts with the path and contains `what`. */
static void check_load_fails(const char *path, unsigned flags, skin_result_t code, const char *what)
{
    skin_context_t ctx = test_context();
    skin_mesh_t m;
    skin_mesh_report_t r;
    skin_result_t rc = skin_mesh_load(&ctx, path, flags, &m, &r);
    int ok = SKIN_CHECK(rc == code);
    ok &= SKIN_CHECK(strncmp(ctx.message, path, strlen(path)) == 0);
    ok &= SKIN_CHECK(strstr(ctx.message, what) != NULL);
    SKIN_CHECK(m.positions == NULL && m.vertex_count == 0);
    if (!ok)
        SKIN_NOTE("rc %d, message '%s' (wanted '%s')", rc, ctx.message, what);
    skin_mesh_destroy(&m);
}

static void test_missing_unreadable_empty(void)
{
    char path[1200];
    check_load_fails(test_file("does_not_exist.obj", path, sizeof path), 0, SKIN_ERR_NOT_FOUND, "cannot open");
    check_load_fails(test_dir_.path, 0, SKIN_ERR_NOT_FOUND, "is a directory");
    test_write_text(test_file("garbage.ply", path, sizeof path), "\x89PNG\r\n\x1a\n not a mesh");
    check_load_fails(path, 0, SKIN_ERR_BAD_INPUT, "not a PLY file");
    test_write_text(test_file("mesh.xyz", path, sizeof path), "1 2 3\n");
    check_load_fails(path, 0, SKIN_ERR_BAD_INPUT, "cannot be read as a mesh");
    test_write_text(test_file("empty.obj", path, sizeof path), "");
    check_load_fails(path, 0, SKIN_ERR_BAD_INPUT, "no triangles");
    test_write_text(test_file("points.obj", path, sizeof path), "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
    check_load_fails(path, 0, SKIN_ERR_BAD_INPUT, "no triangles");
    test_write_text(test_file("flat.obj", path, sizeof path),
                    "v 0 0 0\nv 1 0 0\nv 2 0 0\nvt 0 0\nvt 1 0\nvt 1 1\nf 1/1 2/2 3/3\n");
    check_load_fails(path, 0, SKIN_ERR_BAD_INPUT, "all 1 triangles are degenerate");
    test_write_text(test_file("broken.off", path, sizeof path), "OFF\n3 1 0\n0 0 0\n1 0 0\n");
    check_load_fails(path, 0, SKIN_ERR_BAD_INPUT, "ends after 2 of its 3 vertices");
}

static void test_no_uvs(void)
{
    char path[1200];
    sphere_write_obj(test_file("sphere_nouv.obj", path, sizeof path), SPHERE_NO_UV);
    check_load_fails(path, 0, SKIN_ERR_BAD_INPUT, "has no texture coordinates");
    skin_context_t ctx = test_context();
    skin_mesh_t m;
    skin_mesh_report_t r;
    if (SKIN_CHECK(skin_mesh_load(&ctx, path, SKIN_MESH_ALLOW_NO_UVS, &m, &r) == SKIN_OK)) {
        check_sphere(&m, &r);
        SKIN_CHECK(!m.has_uvs && m.uvs[0].u == 0.0f && m.uvs[0].v == 0.0f);
    }
    skin_mesh_destroy(&m);
    /* some faces with texture coordinates, some without: OpenMesh would read garbage UVs */
    test_write_text(test_file("mixed_uv.obj", path, sizeof path),
                    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvt 1 0\nvt 0 1\n"
                    "f 1/1 3/3 2/2\nf 1 2 4\nf 2/2 3/3 4/1\nf 1/1 4/1 3/3\n");
    check_load_fails(path, 0, SKIN_ERR_BAD_INPUT, ":9: face has no texture coordinates, but the face on line 8 has");
}

static void test_nan_and_bad_indices(void)
{
    char path[1200];
    sphere_write_obj(test_file("sphere_nan.obj", path, sizeof path), SPHERE_NAN);
    char where[64];
    snprintf(where, sizeof where, ":%u: vertex %u has a non-finite position", sphere_row(5, 7) + 2,
             sphere_row(5, 7) + 1);
    check_load_fails(path, 0, SKIN_ERR_BAD_INPUT, where);
    sphere_write_other(test_file("sphere_nan.ply", path, sizeof path), "binary_little_endian", 1);
    snprintf(where, sizeof where, "vertex %u of %u has a non-finite position", sphere_row(3, 2) + 1,
             sphere_file_vertices());
    check_load_fails(path, 0, SKIN_ERR_BAD_INPUT, where);
    sphere_write_other(test_file("sphere_nan_ascii.ply", path, sizeof path), "ascii", 1);
    check_load_fails(path, 0, SKIN_ERR_BAD_INPUT, "has a non-finite value");
    const char *tet_v = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvt 1 0\nvt 0 1\n";
    char text[512];
    snprintf(text, sizeof text, "%sf 1/1 3/3 2/2\nf 1/1 2/2 9/3\n", tet_v);
    test_write_text(test_file("bad_index.obj", path, sizeof path), text);
    check_load_fails(path, 0, SKIN_ERR_BAD_INPUT, ":9: face refers to vertex 9, but 4 vertices precede it");
    snprintf(text, sizeof text, "%sf 0/1 3/3 2/2\n", tet_v);
    test_write_text(test_file("zero_index.obj", path, sizeof path), text);
    check_load_fails(path, 0, SKIN_ERR_BAD_INPUT, "face refers to vertex 0");
    snprintf(text, sizeof text, "%sf 1/1 3/3 2/8\n", tet_v);
    test_write_text(test_file("bad_vt.obj", path, sizeof path), text);
    check_load_fails(path, 0, SKIN_ERR_BAD_INPUT, "face refers to texture coordinate 8, but 3 precede it");
    snprintf(text, sizeof text, "%svt nan 0.5\nf 1/1 3/3 2/2\n", tet_v);
    test_write_text(test_file("nan_uv.obj", path, sizeof path), text);
    check_load_fails(path, 0, SKIN_ERR_BAD_INPUT, ":8: texture coordinate 4 is not a finite number");
    test_write_text(test_file("inf.obj", path, sizeof path), "v 0 0 1e40\n");
    check_load_fails(path, 0, SKIN_ERR_BAD_INPUT, ":1: vertex 1 has a non-finite position");
    test_write_text(test_file("bad_index.off", path, sizeof path), "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
    check_load_fails(path, SKIN_MESH_ALLOW_NO_UVS, SKIN_ERR_BAD_INPUT, ":6: face 0 refers to vertex 7 of 3");
    /* relative (negative) OBJ indices are fine */
    snprintf(text, sizeof text, "%sf -4/-3 -2/-1 -3/-2\nf 1/1 2/2 4/3\nf 1/1 4/3 3/2\nf 2/1 3/2 4/3\n", tet_v);
    test_write_text(test_file("relative.obj", path, sizeof path), text);
    skin_context_t ctx = test_context();
    skin_mesh_t m;
    if (SKIN_CHECK(skin_mesh_load(&ctx, path, 0, &m, NULL) == SKIN_OK))
        SKIN_CHECK(m.vertex_count == 4 && m.triangle_count == 4 && m.boundary_edges == 0);
    else
        SKIN_NOTE("%s", ctx.message);
    skin_mesh_destroy(&m);
}

/* ---------------------------------------------------------------- tests: soups in memory */

/* A tetrahedron given as four separate triangles (12 vertices, jittered far below the tolerance). */
static void tetra_soup(float *p, uint32_t *corners, float *uv, int reverse, float shift)
{
    const float corner[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    const int face[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}}; /* outward */
    for (int f = 0; f < 4; f++)
        for (int k = 0; k < 3; k++) {
            int v = face[f][reverse ? 2 - k : k];
            for (int a = 0; a < 3; a++)
                p[3 * (3 * f + k) + a] = corner[v][a] + shift + (float)((f * 3 + k + a) % 3) * 1e-9f;
            corners[3 * f + k] = (uint32_t)(3 * f + k);
            uv[2 * (3 * f + k)] = (float)v / 4.0f, uv[2 * (3 * f + k) + 1] = (float)f / 4.0f;
        }
}

static void test_build_soups(void)
{
    skin_context_t ctx = test_context();
    skin_mesh_t m;
    skin_mesh_report_t r;
    float p[72], uv[48];
    uint32_t c[24];
    tetra_soup(p, c, uv, 0, 0.0f);
    if (SKIN_CHECK(skin_mesh_build(&ctx, "tet", p, 12, c, uv, 4, 0, &m, &r) == SKIN_OK)) {
        SKIN_CHECK(m.vertex_count == 4 && r.merged_vertices == 8 && m.boundary_edges == 0);
        SKIN_CHECK_NEAR(mesh_six_volume(&m), 1.0, 1e-6); /* 6 x 1/6 */
        SKIN_CHECK(r.flipped_triangles == 0);
        /* the corner at the origin: three right angles, so its normal is the mean of -x, -y, -z */
        for (uint32_t v = 0; v < 4; v++)
            if (skin_vec3_length(m.positions[v]) < 1e-6f) {
                float k = -1.0f / sqrtf(3.0f);
                SKIN_CHECK_NEAR(m.normals[v].x, k, 1e-6);
                SKIN_CHECK_NEAR(m.normals[v].y, k, 1e-6);
                SKIN_CHECK_NEAR(m.normals[v].z, k, 1e-6);
            }
    }
    skin_mesh_destroy(&m);
    /* two tetrahedra, one listed inside out: two shells, one reversed */
    float p2[144], uv2[96];
    uint32_t c2[48];
    tetra_soup(p2, c2, uv2, 0, 0.0f);
    tetra_soup(p2 + 36, c2 + 12, uv2 + 24, 1, 5.0f);
    for (int i = 12; i < 24; i++)
        c2[i] += 12;
    if (SKIN_CHECK(skin_mesh_build(&ctx, "two", p2, 24, c2, uv2, 8, 0, &m, &r) == SKIN_OK)) {
        SKIN_CHECK(m.vertex_count == 8 && r.shells == 2 && r.flipped_shells == 1 && r.flipped_triangles == 4);
        SKIN_CHECK_NEAR(mesh_six_volume(&m), 2.0, 1e-5);
    }
    skin_mesh_destroy(&m);
    /* indices out of range, NaN UVs, no triangles */
    c[5] = 12;
    SKIN_CHECK(skin_mesh_build(&ctx, "tet", p, 12, c, uv, 4, 0, &m, NULL) == SKIN_ERR_BAD_INPUT);
    SKIN_CHECK(strcmp(ctx.message, "tet: triangle 2 refers to vertex 13, but there are 12") == 0);
    c[5] = 5;
    uv[7] = NAN;
    SKIN_CHECK(skin_mesh_build(&ctx, "tet", p, 12, c, uv, 4, 0, &m, NULL) == SKIN_ERR_BAD_INPUT);
    SKIN_CHECK(strstr(ctx.message, "tet: triangle 2 has a non-finite texture coordinate") == ctx.message);
    SKIN_CHECK(skin_mesh_build(&ctx, "tet", p, 12, c, uv, 0, 0, &m, NULL) == SKIN_ERR_BAD_INPUT);
    SKIN_CHECK(strcmp(ctx.message, "tet: no triangles") == 0);
}

/* Points farther apart than the tolerance stay apart; a Moebius strip cannot be oriented. */
static void test_weld_tolerance_and_moebius(void)
{
    skin_context_t ctx = test_context();
    skin_mesh_t m;
    skin_mesh_report_t r;
    /* two triangles sharing an edge up to 1e-4 (far above 1e-6 x diagonal): not welded */
    float p[18] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 0, 0, 1, 1, 0, 0, 1.0001f, 0};
    uint32_t c[6] = {0, 1, 2, 3, 4, 5};
    float uv[12] = {0};
    if (SKIN_CHECK(skin_mesh_build(&ctx, "gap", p, 6, c, uv, 2, 0, &m, &r) == SKIN_OK))
        SKIN_CHECK(m.vertex_count == 5 && r.merged_vertices == 1 && m.boundary_edges == 6);
    skin_mesh_destroy(&m);
    p[16] = 1.0f + 1e-7f; /* within 1e-6 x diagonal (1.41e-6): welded */
    if (SKIN_CHECK(skin_mesh_build(&ctx, "gap", p, 6, c, uv, 2, 0, &m, &r) == SKIN_OK))
        SKIN_CHECK(m.vertex_count == 4 && m.boundary_edges == 4);
    skin_mesh_destroy(&m);

    enum { N = 24 };
    float mp[2 * N * 3], muv[N * 12] = {0};
    uint32_t mc[N * 6];
    for (int i = 0; i < N; i++) {
        double a = 2.0 * TEST_PI * i / N, w = 0.3 * cos(0.5 * a);
        for (int s = 0; s < 2; s++) {
            double off = s ? w : -w, h = s ? 0.3 * sin(0.5 * a) : -0.3 * sin(0.5 * a);
            mp[3 * (2 * i + s)] = (float)((1.0 + off) * cos(a));
            mp[3 * (2 * i + s) + 1] = (float)((1.0 + off) * sin(a));
            mp[3 * (2 * i + s) + 2] = (float)h;
        }
    }
    for (int i = 0; i < N; i++) {
        uint32_t a0 = 2u * i, a1 = 2u * i + 1, b0 = 2u * ((i + 1) % N), b1 = b0 + 1;
        if (i == N - 1) { /* the half twist: the rails swap */
            uint32_t t = b0;
            b0 = b1, b1 = t;
        }
        uint32_t q[6] = {a0, b0, b1, a0, b1, a1};
        memcpy(mc + 6 * i, q, sizeof q);
    }
    SKIN_CHECK(skin_mesh_build(&ctx, "moebius", mp, 2 * N, mc, muv, 2 * N, 0, &m, NULL) == SKIN_ERR_BAD_INPUT);
    SKIN_CHECK(strstr(ctx.message, "moebius: not orientable") == ctx.message);
    SKIN_CHECK(m.positions == NULL);
}

/* ---------------------------------------------------------------- tests: per-sample helpers */

static void test_uv_and_closest_point(void)
{
    skin_context_t ctx = test_context();
    skin_mesh_t m;
    float p[9] = {0, 0, 0, 2, 0, 0, 0, 1, 0};
    uint32_t c[3] = {0, 1, 2};
    float uv[6] = {0.1f, 0.2f, 0.9f, 0.2f, 0.1f, 0.7f};
    if (!SKIN_CHECK(skin_mesh_build(&ctx, "tri", p, 3, c, uv, 1, 0, &m, NULL) == SKIN_OK))
        return;
    skin_uv_t at = skin_mesh_uv_at(&m, 0, 0.25f, 0.5f);
    SKIN_CHECK_NEAR(at.u, 0.1 + 0.8 * 0.25, 1e-6);
    SKIN_CHECK_NEAR(at.v, 0.2 + 0.5 * 0.5, 1e-6);
    /* closest points against a dense barycentric search, for points in every Voronoi region */
    const float q[9][3] = {{0.5f, 0.25f, 0.3f}, {-1, -1, 0.2f}, {3, -0.5f, 0}, {-0.2f, 2, -1}, {1, -1, 0.5f},
                           {-1, 0.5f, 0}, {1.5f, 1, 0.1f}, {1, 0.5f, 0}, {0.2f, 0.1f, -2}};
    for (int i = 0; i < 9; i++) {
        skin_vec3_t x = skin_vec3(q[i][0], q[i][1], q[i][2]);
        float b1, b2;
        skin_vec3_t cp = skin_mesh_closest_point(&m, 0, x, &b1, &b2);
        double best = INFINITY;
        for (int s = 0; s <= 400; s++)
            for (int t = 0; s + t <= 400; t++) {
                skin_vec3_t y = skin_vec3(2.0f * s / 400.0f, t / 400.0f, 0.0f);
                double d = skin_vec3_length(skin_vec3_sub(x, y));
                best = d < best ? d : best;
            }
        double d = skin_vec3_length(skin_vec3_sub(x, cp));
        SKIN_CHECK(d <= best + 1e-6 && d >= best - 4e-3); /* grid spacing 2/400 by 1/400 */
        SKIN_CHECK(b1 >= 0.0f && b2 >= 0.0f && b1 + b2 <= 1.0f + 1e-6f);
        skin_vec3_t from_b = skin_vec3(2.0f * b1, b2, 0.0f);
        SKIN_CHECK(skin_vec3_length(skin_vec3_sub(from_b, cp)) < 1e-6f);
    }
    skin_mesh_destroy(&m);
}

/* ---------------------------------------------------------------- the bundled head */

static void test_bundled_head(void)
{
    char path[1200];
    if (!skin_test_head_file(path, sizeof path, "head.obj")[0]) {
        SKIN_SKIP("the bundled head (scenes/head/head.obj) not found under $SKIN_SOURCE_DIR or $SKIN_SHARED_DIR");
        return;
    }
    skin_context_t ctx = test_context();
    skin_mesh_t m, inner;
    skin_mesh_report_t r;
    if (!SKIN_CHECK(skin_mesh_load(&ctx, path, SKIN_MESH_DEFAULT, &m, &r) == SKIN_OK)) {
        SKIN_NOTE("%s", ctx.message);
        return;
    }
    char line[512];
    skin_mesh_report_format(&r, "head.obj", line, sizeof line);
    skin_vec3_t size = skin_vec3_sub(m.bbox_max, m.bbox_min);
    SKIN_NOTE("head.obj: %u file vertices -> %u welded (%u merged, tolerance %.2g), %u triangles, %u shells",
              r.file_vertices, m.vertex_count, r.merged_vertices, r.weld_tolerance, m.triangle_count, r.shells);
    SKIN_NOTE("head.obj: %u boundary edges, %u non-manifold edges; bbox %.3f x %.3f x %.3f; loaded in %.1f ms",
              m.boundary_edges, m.nonmanifold_edges, size.x, size.y, size.z, 1e3 * r.seconds);
    SKIN_NOTE("head.obj: repairs: %s", line[0] ? line : "none");
    SKIN_CHECK(r.merged_vertices > 0); /* the file splits vertices at UV seams */
    SKIN_CHECK(m.has_uvs && mesh_normals_unit(&m));
    SKIN_CHECK(skin_mesh_check_closed(&ctx, "head.obj", &m, 1) == SKIN_OK);
    if (skin_mesh_check_closed(&ctx, "head.obj", &m, 0) != SKIN_OK)
        SKIN_NOTE("%s", ctx.message);
    float t = 1e-3f * skin_vec3_length(size);
    uint32_t folded = 0;
    if (SKIN_CHECK(skin_mesh_offset(&ctx, &m, t, &inner, &folded) == SKIN_OK))
        SKIN_NOTE("head.obj: offset by %.4g (1e-3 of the diagonal): %u folded triangles", t, folded);
    skin_mesh_destroy(&inner);
    skin_mesh_destroy(&m);
}

/* ---------------------------------------------------------------- main */

static void test_dir_remove(void)
{
    const char *names[] = {"sphere.obj", "sphere_seam.obj", "sphere_offset.obj", "sphere_ascii.ply",
                           "sphere_binary.ply", "sphere.off", "sphere_inward.obj", "sphere_mixed.obj",
                           "sphere_repairs.obj", "sphere_open.obj", "sphere_fin.obj", "garbage.ply", "mesh.xyz",
                           "empty.obj", "points.obj", "flat.obj", "broken.off", "sphere_nouv.obj", "mixed_uv.obj",
                           "sphere_nan.obj", "sphere_nan.ply", "sphere_nan_ascii.ply", "bad_index.obj",
                           "zero_index.obj", "bad_vt.obj", "nan_uv.obj", "inf.obj", "bad_index.off", "relative.obj"};
    char path[1200];
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        remove(test_file(names[i], path, sizeof path));
    SKIN_CHECK(rmdir(test_dir_.path) == 0); /* every file the tests wrote is listed above */
}

int main(void)
{
    test_dir_init();
    SKIN_RUN(test_sphere_obj_welds_and_closes);
    SKIN_RUN(test_seam_keeps_both_uvs);
    SKIN_RUN(test_offset_sphere);
    SKIN_RUN(test_ply_and_off_load);
    SKIN_RUN(test_orientation_repairs);
    SKIN_RUN(test_degenerate_repairs);
    SKIN_RUN(test_open_and_nonmanifold);
    SKIN_RUN(test_missing_unreadable_empty);
    SKIN_RUN(test_no_uvs);
    SKIN_RUN(test_nan_and_bad_indices);
    SKIN_RUN(test_build_soups);
    SKIN_RUN(test_weld_tolerance_and_moebius);
    SKIN_RUN(test_uv_and_closest_point);
    SKIN_RUN(test_bundled_head);
    skin_test_state_.current = "cleanup";
    test_dir_remove();
    return skin_test_finish();
}
