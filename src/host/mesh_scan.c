/*
 * mesh_scan.c — the first pass over OBJ, OFF and PLY files (see mesh_scan.h).
 *
 * Line by line, no allocation beyond the line buffer. OBJ is held to a strict grammar
 * (the OBJ section says which): only what OpenMesh's reader parses the same way we do
 * gets through. OFF and PLY numbers are read with strtod (which, unlike OpenMesh's
 * iostreams, understands "nan" and "inf", so it can tell the user), indices with
 * strtol. OBJ indices are 1-based and may be negative (relative to the vertices listed
 * so far); OFF and PLY indices are 0-based.
 */
#define _POSIX_C_SOURCE 200809L
#include "host/mesh_scan.h"

#include <ctype.h>
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

/* One open file read line by line; `number` is the 1-based line of `text`. */
typedef struct scan_reader {
    FILE *file;
    char *text;
    size_t capacity;
    unsigned long number;
    unsigned long control_line; /* first line holding a NUL or control byte (0: none) */
} scan_reader_t;

static int scan_next_line(scan_reader_t *r)
{
    ssize_t n = getline(&r->text, &r->capacity, r->file);
    if (n < 0)
        return 0;
    r->number++;
    /* A NUL hides the rest of the line from this scan but not from OpenMesh's reader,
     * which then sees what was never checked: text formats are text. */
    for (ssize_t i = 0; i < n && !r->control_line; ++i) {
        unsigned char c = (unsigned char)r->text[i];
        if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r' && c != '\v' && c != '\f') || c == 0x7f)
            r->control_line = r->number;
    }
    return 1;
}

static const char *scan_skip_space(const char *s)
{
    while (*s && isspace((unsigned char)*s))
        s++;
    return s;
}

/* Read up to `max` numbers from s; returns how many; *end is after the last one read. */
static int scan_numbers(const char *s, double *out, int max, const char **end)
{
    int n = 0;
    while (n < max) {
        char *stop;
        double x = strtod(s, &stop);
        if (stop == s)
            break;
        out[n++] = x;
        s = stop;
    }
    if (end)
        *end = s;
    return n;
}

static int scan_is_float(double x) { return isfinite(x) && fabs(x) <= FLT_MAX; }

static int scan_all_float(const double *x, int n)
{
    for (int i = 0; i < n; i++)
        if (!scan_is_float(x[i]))
            return 0;
    return 1;
}

/* ---------------------------------------------------------------- OBJ
 *
 * The grammar, strictly (what skinvdb accepts; OpenMesh's reader is never asked to cope
 * with anything else, because it does not: a vertex line it cannot parse is dropped
 * while the next pass still counts it, and a face then sets a texture coordinate on a
 * vertex that does not exist, a heap overflow inside OpenMesh):
 *   line      = blank* [statement] blank*            (blank: space or tab; CRLF allowed)
 *   statement = "#" any*                              comment
 *             | "v" number{3} | "v" number{6}         position [colour, ignored]
 *             | "vt" number{2,3} | "vn" number{3}
 *             | "f" corner*                           v | v/vt | v/vt/vn | v//vn
 *             | "o" | "g" | "s" | "l" | "usemtl" | "mtllib", any*   (ignored by us)
 *   number    = [+-] (digit+ ["." digit*] | "." digit+) [(e|E) [+-] digit+], then a blank
 *               or the end of the line: the numbers libstdc++'s `>> float` reads whole;
 *               finite in float range (no nan, inf, hex, "0E" or "1,"),
 *   index     = ["-"] digit+, 1-based, naming one listed before it (negative: relative).
 * Faces give texture coordinates to all corners or none, and all faces alike. A face that
 * names a vertex twice is dropped when fewer than three distinct vertices remain (as
 * OpenMesh does) and refused otherwise (OpenMesh keeps the polygon without the repeat but
 * deals out its texture coordinates in file order, so they land on the wrong corners).
 */

static int obj_blank(char c) { return c == ' ' || c == '\t'; }

static const char *obj_skip_blank(const char *s)
{
    while (obj_blank(*s))
        s++;
    return s;
}

static int obj_end(char c) { return c == '\0' || obj_blank(c); }

/* One number of the grammar above at s; its end, or NULL when s does not hold one. */
static const char *obj_number(const char *s, double *out)
{
    const char *c = s;
    if (*c == '+' || *c == '-')
        c++;
    int digits = 0;
    while (isdigit((unsigned char)*c))
        c++, digits++;
    if (*c == '.') {
        c++;
        while (isdigit((unsigned char)*c))
            c++, digits++;
    }
    if (!digits)
        return NULL;
    if (*c == 'e' || *c == 'E') {
        c++;
        if (*c == '+' || *c == '-')
            c++;
        if (!isdigit((unsigned char)*c))
            return NULL;
        while (isdigit((unsigned char)*c))
            c++;
    }
    if (!obj_end(*c))
        return NULL;
    char *stop;
    *out = strtod(s, &stop);
    return stop == c ? c : NULL;
}

/* The numbers of a v/vt/vn line: how many (up to max + 1, so a surplus shows), or -1 when a
 * field is not a number; *bad is the offending field. */
static int obj_numbers(const char *s, double *out, int max, const char **bad)
{
    int n = 0;
    for (s = obj_skip_blank(s); *s && n <= max; s = obj_skip_blank(s)) {
        double x;
        const char *end = obj_number(s, &x);
        if (!end) { /* "nan", "inf": read, so that the message can say what is wrong with them */
            char *stop;
            x = strtod(s, &stop);
            end = !isfinite(x) && stop != s && obj_end(*stop) ? stop : NULL;
        }
        if (!end) {
            *bad = s;
            return -1;
        }
        if (n < max)
            out[n] = x;
        n++;
        s = end;
    }
    return n;
}

/* The length of the field at s to quote in a message: up to a blank, 24 bytes or the
 * first byte that is not printable ASCII (a message is one line of text). */
static int obj_field_length(const char *s)
{
    int n = 0;
    while (!obj_end(s[n]) && n < 24 && isprint((unsigned char)s[n]))
        n++;
    return n;
}

/* An index of the grammar at s, resolved against `count` listed so far (1-based result);
 * its end, or NULL when malformed; *resolved is 0 when it names nothing listed. */
static const char *obj_index(const char *s, uint32_t count, long *raw, uint32_t *resolved)
{
    const char *c = s + (*s == '-');
    if (!isdigit((unsigned char)*c))
        return NULL;
    errno = 0;
    char *stop;
    long i = strtol(s, &stop, 10);
    while (isdigit((unsigned char)*c))
        c++;
    if (stop != c)
        return NULL;
    *raw = i;
    long r = errno ? 0 : i > 0 ? i : (long)count + i + 1;
    *resolved = (i == 0 || r < 1 || r > (long)count) ? 0 : (uint32_t)r;
    return c;
}

typedef struct scan_obj_state {
    uint32_t vertices, texcoords, normals;
    uint32_t faces_with_uv, faces_without_uv;
    unsigned long first_with_uv, first_without_uv; /* line numbers */
    uint32_t *index;                                /* one polygon's vertex indices */
    int index_capacity;
} scan_obj_state_t;

static skin_result_t obj_corner_error(skin_context_t *ctx, const char *path, const scan_reader_t *r, const char *s)
{
    return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                      "%s:%lu: malformed face corner '%.*s' (v, v/vt, v/vt/vn or v//vn with integer indices)", path,
                      r->number, obj_field_length(s), s);
}

/* One corner "v[/[vt][/vn]]" at s; its end, or NULL after setting the error. */
static const char *obj_corner(skin_context_t *ctx, const char *path, const scan_reader_t *r, const char *s,
                              const scan_obj_state_t *st, uint32_t *vertex, int *with_uv)
{
    long raw;
    uint32_t resolved;
    const char *c = obj_index(s, st->vertices, &raw, &resolved);
    if (!c) {
        obj_corner_error(ctx, path, r, s);
        return NULL;
    }
    if (!resolved) {
        skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: face refers to vertex %ld, but %u vertices precede it", path,
                   r->number, raw, st->vertices);
        return NULL;
    }
    *vertex = resolved;
    *with_uv = 0;
    if (*c == '/' && c[1] != '/') {
        c = obj_index(c + 1, st->texcoords, &raw, &resolved);
        if (!c) {
            obj_corner_error(ctx, path, r, s);
            return NULL;
        }
        if (!resolved) {
            skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: face refers to texture coordinate %ld, but %u precede it",
                       path, r->number, raw, st->texcoords);
            return NULL;
        }
        *with_uv = 1;
    }
    if (*c == '/') {
        c = obj_index(c + (c[1] == '/' && !*with_uv ? 2 : 1), st->normals, &raw, &resolved);
        if (!c) {
            obj_corner_error(ctx, path, r, s);
            return NULL;
        }
        if (!resolved) {
            skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: face refers to normal %ld, but %u precede it", path,
                       r->number, raw, st->normals);
            return NULL;
        }
    }
    if (!obj_end(*c)) {
        obj_corner_error(ctx, path, r, s);
        return NULL;
    }
    return c;
}

/* How many distinct vertices the polygon names. */
static int obj_distinct(const uint32_t *index, int n)
{
    int distinct = 0;
    for (int i = 0; i < n; i++) {
        int seen = 0;
        for (int j = 0; j < i && !seen; j++)
            seen = index[j] == index[i];
        distinct += !seen;
    }
    return distinct;
}

static skin_result_t scan_obj_face(skin_context_t *ctx, const char *path, const scan_reader_t *r, const char *s,
                                   scan_obj_state_t *st, skin_mesh_scan_t *scan)
{
    int n = 0, with_uv = 0;
    for (s = obj_skip_blank(s); *s; s = obj_skip_blank(s)) {
        uint32_t v;
        int uv;
        s = obj_corner(ctx, path, r, s, st, &v, &uv);
        if (!s)
            return SKIN_ERR_BAD_INPUT;
        if (n == st->index_capacity) {
            if (st->index_capacity > (1 << 24))
                return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: face has too many corners", path, r->number);
            int cap = st->index_capacity ? 2 * st->index_capacity : 16;
            uint32_t *grown = realloc(st->index, (size_t)cap * sizeof *grown);
            if (!grown)
                return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", path);
            st->index = grown;
            st->index_capacity = cap;
        }
        st->index[n++] = v;
        with_uv += uv;
    }
    if (with_uv != 0 && with_uv != n)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: face gives texture coordinates to some corners only",
                          path, r->number);
    /* n * n is small: a face line with thousands of corners is not a skin mesh either */
    int distinct = n <= 4096 ? obj_distinct(st->index, n) : n;
    if (distinct != n && distinct >= 3)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                          "%s:%lu: face names a vertex twice (its texture coordinates would shift to other corners)",
                          path, r->number);
    if (with_uv) {
        if (st->faces_with_uv++ == 0)
            st->first_with_uv = r->number;
    } else if (st->faces_without_uv++ == 0) {
        st->first_without_uv = r->number;
    }
    scan->face_count++;
    if (distinct < 3)
        scan->dropped_faces++;
    return SKIN_OK;
}

/* What one kind of v/vt/vn line holds. */
typedef struct obj_attribute_kind {
    const char *what, *expected; /* "vertex", "x y z" */
    const char *nonfinite;       /* what a NaN or Inf in it is called */
    int min, max, also;          /* min to max numbers, or `also` (0: no other count) */
} obj_attribute_kind_t;

static const obj_attribute_kind_t obj_vertex = {"vertex", "x y z, or x y z r g b",
                                                "has a non-finite position (NaN, Inf or beyond float range)", 3, 3, 6};
static const obj_attribute_kind_t obj_texcoord = {"texture coordinate", "u v or u v w",
                                                  "is not a finite number (NaN UV, or beyond float range)", 2, 3, 0};
static const obj_attribute_kind_t obj_normal = {"normal", "x y z", "is not finite (NaN, Inf or beyond float range)",
                                                3, 3, 0};

/* A v, vt or vn line: the numbers its kind takes, finite floats. */
static skin_result_t obj_attribute(skin_context_t *ctx, const char *path, const scan_reader_t *r, const char *s,
                                   const obj_attribute_kind_t *k, uint32_t *count)
{
    const char *what = k->what, *expected = k->expected;
    int min = k->min, max = k->max, also = k->also;
    double x[6];
    const char *bad = NULL;
    int n = obj_numbers(s, x, also > max ? also : max, &bad);
    if (n < 0)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: malformed %s: '%.*s' is not a number (%s expected)",
                          path, r->number, what, obj_field_length(bad), bad, expected);
    if (!(n >= min && n <= max) && n != also)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: malformed %s: %d numbers where %s expected", path,
                          r->number, what, n, expected);
    if (!scan_all_float(x, n < max ? n : max))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: %s %u %s", path, r->number, what, *count + 1,
                          k->nonfinite);
    if (++*count == UINT32_MAX / 4)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: too many %s lines", path, what);
    return SKIN_OK;
}

/* mtllib: OpenMesh opens "<folder of the OBJ>/<rest of the line>" and reads it whole, so
 * that must be a regular file or nothing (not a device, a pipe or a folder). */
static skin_result_t obj_mtllib(skin_context_t *ctx, const char *path, const scan_reader_t *r, const char *s)
{
    s = obj_skip_blank(s);
    size_t len = strlen(s);
    while (len && obj_blank(s[len - 1]))
        len--;
    const char *slash = strrchr(path, '/');
    int dir = slash ? (int)(slash - path + 1) : 0;
    char material[4096];
    if ((size_t)snprintf(material, sizeof material, "%.*s%s%.*s", dir, path, dir ? "" : "./", (int)len, s) >=
        sizeof material)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: mtllib name too long", path, r->number);
    struct stat st;
    if (stat(material, &st) == 0 && !S_ISREG(st.st_mode))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: mtllib names %s, which is not a regular file", path,
                          r->number, material);
    return SKIN_OK;
}

static int obj_keyword(const char *s, size_t n, const char *word)
{
    return strlen(word) == n && strncmp(s, word, n) == 0;
}

static skin_result_t scan_obj_line(skin_context_t *ctx, const char *path, scan_reader_t *r, scan_obj_state_t *st,
                                   skin_mesh_scan_t *scan)
{
    /* The line without its end (LF, CRLF) and trailing blanks; only spaces and tabs inside. */
    char *text = r->text;
    size_t len = strlen(text);
    if (len && text[len - 1] == '\n')
        len--;
    if (len && text[len - 1] == '\r')
        len--;
    while (len && obj_blank(text[len - 1]))
        len--;
    text[len] = '\0';
    for (size_t i = 0; i < len; i++)
        if (isspace((unsigned char)text[i]) && !obj_blank(text[i]))
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: a line break or form feed inside a line (OBJ fields "
                              "are separated by spaces or tabs)", path, r->number);
    const char *s = obj_skip_blank(text);
    if (!*s || *s == '#')
        return SKIN_OK;
    size_t n = 0;
    while (!obj_end(s[n]))
        n++;
    const char *rest = s + n;
    if (obj_keyword(s, n, "v"))
        return obj_attribute(ctx, path, r, rest, &obj_vertex, &st->vertices);
    if (obj_keyword(s, n, "vt"))
        return obj_attribute(ctx, path, r, rest, &obj_texcoord, &st->texcoords);
    if (obj_keyword(s, n, "vn"))
        return obj_attribute(ctx, path, r, rest, &obj_normal, &st->normals);
    if (obj_keyword(s, n, "f"))
        return scan_obj_face(ctx, path, r, rest, st, scan);
    if (obj_keyword(s, n, "mtllib"))
        return obj_mtllib(ctx, path, r, rest);
    if (obj_keyword(s, n, "o") || obj_keyword(s, n, "g") || obj_keyword(s, n, "s") || obj_keyword(s, n, "l") ||
        obj_keyword(s, n, "usemtl"))
        return SKIN_OK;
    return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                      "%s:%lu: unsupported OBJ statement '%.*s' (skinvdb reads v, vt, vn, f; o, g, s, l, usemtl and "
                      "mtllib are skipped)", path, r->number, obj_field_length(s), s);
}

static skin_result_t scan_obj(skin_context_t *ctx, const char *path, scan_reader_t *r, skin_mesh_scan_t *scan)
{
    scan_obj_state_t st;
    memset(&st, 0, sizeof st);
    skin_result_t rc = SKIN_OK;
    while (rc == SKIN_OK && scan_next_line(r))
        rc = scan_obj_line(ctx, path, r, &st, scan);
    free(st.index);
    if (rc != SKIN_OK)
        return rc;
    if (st.faces_with_uv && st.faces_without_uv) {
        if (st.first_with_uv < st.first_without_uv)
            return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                              "%s:%lu: face has no texture coordinates, but the face on line %lu has (all or none)",
                              path, st.first_without_uv, st.first_with_uv);
        return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                          "%s:%lu: face has texture coordinates, but the face on line %lu has none (all or none)", path,
                          st.first_with_uv, st.first_without_uv);
    }
    scan->vertex_count = st.vertices;
    scan->vertices_known = scan->faces_known = scan->faces_inspected = 1;
    return SKIN_OK;
}

/* ---------------------------------------------------------------- OFF and PLY bodies */

/* The next line that is neither blank nor a comment; NULL at the end of the file. */
static const char *scan_next_content(scan_reader_t *r)
{
    while (scan_next_line(r)) {
        const char *s = scan_skip_space(r->text);
        if (*s && *s != '#')
            return s;
    }
    return NULL;
}

/* `count` vertex lines: the first `coords` numbers must be finite floats (more may follow). */
/* `count` vertex lines of `coords` numbers; exact: no more numbers may follow on the line
 * (OpenMesh reads OFF as a stream of numbers, not lines: a surplus shifts every later value). */
static skin_result_t scan_vertex_lines(skin_context_t *ctx, const char *path, scan_reader_t *r, uint32_t count,
                                       int coords, int exact)
{
    exact = exact && coords <= 16;
    coords = coords < 16 ? coords : 16;
    for (uint32_t i = 0; i < count; i++) {
        const char *s = scan_next_content(r);
        double x[16]; /* the first 16 values are checked */
        if (!s)
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: ends after %u of its %u vertices", path, i, count);
        const char *end = s;
        int n = scan_numbers(s, x, coords, &end);
        double extra;
        if (n < coords || (exact && scan_numbers(end, &extra, 1, NULL) > 0))
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: vertex %u is malformed (%d numbers expected)", path,
                              r->number, i, coords);
        if (!scan_all_float(x, coords))
            return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                              "%s:%lu: vertex %u has a non-finite value (NaN, Inf or beyond float range)", path,
                              r->number, i);
    }
    return SKIN_OK;
}

/* One whole token of digits at s (after blanks): its value, or -1 (a sign, a glued
 * character or no digits). *end is after it. */
static long scan_face_token(const char *s, const char **end)
{
    s = scan_skip_space(s);
    const char *c = s;
    while (isdigit((unsigned char)*c))
        c++;
    *end = c;
    if (c == s || c - s > 9 || (*c && !isspace((unsigned char)*c)))
        return -1;
    return strtol(s, NULL, 10);
}

/*
 * `count` polygon lines "n i0 ... i(n-1)" with 0-based indices below `vertices`, each a
 * whole token of digits, and nothing else on the line: OpenMesh reads faces as a stream of
 * numbers, so "1-3" is index 1 and then a face of -3 (4 billion) vertices, and a face
 * colour after the indices is read as the next face's vertex count.
 */
static skin_result_t scan_face_lines(skin_context_t *ctx, const char *path, scan_reader_t *r, uint32_t count,
                                     uint32_t vertices, skin_mesh_scan_t *scan)
{
    long index[64]; /* repeats are looked for among a polygon's first 64 vertices */
    for (uint32_t i = 0; i < count; i++) {
        const char *s = scan_next_content(r), *stop;
        if (!s)
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: ends after %u of its %u faces", path, i, count);
        long n = scan_face_token(s, &stop);
        if (n < 0)
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: face %u is malformed (a vertex count expected)", path,
                              r->number, i);
        int repeat = 0;
        for (long k = 0; k < n; k++) {
            s = stop;
            if (!*scan_skip_space(s))
                return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: face %u lists fewer than %ld vertices", path,
                                  r->number, i, n);
            long v = scan_face_token(s, &stop);
            if (v < 0)
                return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: face %u has a malformed vertex index", path,
                                  r->number, i);
            if (v >= (long)vertices)
                return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: face %u refers to vertex %ld of %u", path,
                                  r->number, i, v, vertices);
            for (long j = 0; j < k && j < 64; j++)
                repeat |= index[j] == v;
            if (k < 64)
                index[k] = v;
        }
        if (*scan_skip_space(stop))
            return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                              "%s:%lu: face %u has more than its %ld vertex indices on its line (no face colours)",
                              path, r->number, i, n);
        if (n < 3 || repeat)
            scan->dropped_faces++;
    }
    return SKIN_OK;
}

/* ---------------------------------------------------------------- OFF */

/* A count: a whole token of digits (OpenMesh reads "901.0" as 901 and "9000plyAf" as 9000). */
static int scan_count(const char *s, uint32_t *out)
{
    char *stop;
    errno = 0;
    s = scan_skip_space(s);
    long long v = isdigit((unsigned char)*s) ? strtoll(s, &stop, 10) : -1;
    if (v < 0 || stop == s || errno || (*stop && !isspace((unsigned char)*stop)) || v >= (long long)UINT32_MAX / 4)
        return 0;
    *out = (uint32_t)v;
    return 1;
}

static skin_result_t scan_off(skin_context_t *ctx, const char *path, scan_reader_t *r, skin_mesh_scan_t *scan)
{
    const char *s = scan_next_content(r);
    if (!s)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: empty OFF file", path);
    const char *magic = s;
    while (*s && !isspace((unsigned char)*s))
        s++;
    size_t len = (size_t)(s - magic);
    if (len < 3 || strncmp(s - 3, "OFF", 3) != 0)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: not an OFF file (no OFF header)", path);
    /* Binary OFF: OpenMesh reserves memory for whatever counts the bytes claim, before
     * reading any (a 26-byte file asked for 4.7 GB); rare enough to refuse. */
    if (strstr(s, "BINARY"))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: binary OFF is not supported (use PLY or OBJ)", path);
    if (isdigit((unsigned char)*scan_skip_space(s)))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                          "%s:%lu: counts on the OFF header line are not read by OpenMesh; put them on the next line",
                          path, r->number);
    int texcoords = strncmp(magic, "ST", 2) == 0;
    int normals = !texcoords && memchr(magic, 'N', len) != NULL;
    int homogeneous = memchr(magic, '4', len) != NULL;
    int colours = memchr(magic, 'C', len) != NULL; /* COFF: 3 or 4 colour values, any type */
    s = scan_next_content(r);
    uint32_t nv, nf;
    const char *rest;
    double counts[3];
    if (!s || scan_numbers(s, counts, 3, &rest) < 2 || !scan_count(s, &nv))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: vertex and face counts expected after the OFF header "
                          "(OpenMesh wants them on their own line)", path, r->number);
    /* Each count a whole token of digits: OpenMesh reads "3-360" as 3 vertices and -360 faces. */
    for (const char *c = scan_skip_space(s); *c && !isspace((unsigned char)*c); ++c)
        if (!isdigit((unsigned char)*c))
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: malformed vertex count", path, r->number);
    while (*s && !isspace((unsigned char)*s))
        s++;
    for (const char *c = scan_skip_space(s); *c && !isspace((unsigned char)*c); ++c)
        if (!isdigit((unsigned char)*c))
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: malformed face count", path, r->number);
    if (!scan_count(s, &nf))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: malformed face count", path, r->number);
    int coords = 3 + homogeneous + (normals ? 3 : 0) + (texcoords ? 2 : 0);
    skin_result_t rc = scan_vertex_lines(ctx, path, r, nv, coords, !colours);
    if (rc == SKIN_OK)
        rc = scan_face_lines(ctx, path, r, nf, nv, scan);
    if (rc != SKIN_OK)
        return rc;
    scan->vertex_count = nv;
    scan->face_count = nf;
    scan->vertices_known = scan->faces_known = scan->faces_inspected = 1;
    return SKIN_OK;
}

/* ---------------------------------------------------------------- PLY */

typedef struct scan_ply_header {
    int ascii;
    int format_seen;
    int vertex_first;         /* the vertex element comes first (its lines follow the header) */
    int vertex_scalars;       /* scalar properties of the vertex element; -1 if it has a list */
    int face_simple;          /* the face element follows and holds only the index list */
    int element_index;        /* elements seen so far */
    int in_vertex, in_face;   /* which element the following properties belong to */
    int face_properties;
    uint64_t element_count;   /* entries of the element being declared */
    uint64_t entry_binary;    /* its smallest entry in binary: the scalars and list counts */
    uint64_t entry_ascii;     /* and in ASCII: one digit and a separator per property */
    uint64_t body_binary, body_ascii; /* the smallest body the elements so far need */
} scan_ply_header_t;

/* The size in bytes of a PLY scalar type name; 0 for a name that is none. */
static int scan_ply_type(const char *s, size_t n)
{
    static const int bytes[] = {1, 1, 2, 2, 4, 4, 4, 8, 1, 1, 2, 2, 4, 4, 4, 8};
    static const char *const types[] = {"char",  "uchar", "short", "ushort", "int",    "uint",
                                        "float", "double", "int8", "uint8",  "int16",  "uint16",
                                        "int32", "uint32", "float32", "float64"};
    for (size_t i = 0; i < sizeof types / sizeof types[0]; ++i)
        if (strlen(types[i]) == n && strncmp(s, types[i], n) == 0)
            return bytes[i];
    return 0;
}

/* Split a header line into at most 8 words (pointers into `copy`); returns the count. */
static int scan_ply_words(const char *s, char *copy, size_t size, char **word)
{
    snprintf(copy, size, "%s", s);
    int n = 0;
    for (char *c = copy; *c && n < 8;) {
        while (*c && isspace((unsigned char)*c))
            *c++ = '\0';
        if (!*c)
            break;
        word[n++] = c;
        while (*c && !isspace((unsigned char)*c))
            c++;
    }
    return n;
}

/*
 * The header grammar, strictly: OpenMesh's PLY reader loops or allocates without bound on
 * malformed headers (a mangled "element" or "property" line), so nothing but
 *   format ascii|binary_little_endian|binary_big_endian 1.0 · comment … · obj_info … ·
 *   element NAME COUNT · property TYPE NAME · property list TYPE TYPE NAME
 * in printable ASCII reaches it.
 */
static skin_result_t scan_ply_grammar(skin_context_t *ctx, const char *path, const scan_reader_t *r, const char *s,
                                      int elements)
{
    for (const unsigned char *c = (const unsigned char *)s; *c; ++c)
        if ((*c < 0x20 && *c != '\t' && *c != '\r' && *c != '\n') || *c > 0x7e)
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: PLY header holds a non-text byte", path, r->number);
    if (strncmp(s, "comment", 7) == 0 || strncmp(s, "obj_info", 8) == 0)
        return SKIN_OK;
    char copy[512], *w[8];
    int n = scan_ply_words(s, copy, sizeof copy, w);
    int ok = 0;
    if (n == 3 && strcmp(w[0], "format") == 0)
        ok = (strcmp(w[1], "ascii") == 0 || strcmp(w[1], "binary_little_endian") == 0 ||
              strcmp(w[1], "binary_big_endian") == 0) && strcmp(w[2], "1.0") == 0;
    else if (n == 3 && strcmp(w[0], "element") == 0) {
        uint32_t count;
        ok = scan_count(w[2], &count);
    } else if (n == 3 && strcmp(w[0], "property") == 0)
        ok = elements > 0 && scan_ply_type(w[1], strlen(w[1]));
    else if (n == 5 && strcmp(w[0], "property") == 0 && strcmp(w[1], "list") == 0)
        ok = elements > 0 && scan_ply_type(w[2], strlen(w[2])) && scan_ply_type(w[3], strlen(w[3]));
    if (!ok)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: malformed PLY header line", path, r->number);
    return SKIN_OK;
}

/* Add the element declared last to the smallest body size (counts < 2^30, entries small). */
static skin_result_t scan_ply_close_element(skin_context_t *ctx, const char *path, const scan_reader_t *r,
                                            scan_ply_header_t *h)
{
    /* an element without properties takes no bytes, so its count is not bounded by the file */
    if (h->element_index > 0 && h->entry_ascii == 0)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: PLY element %d has no properties", path, r->number,
                          h->element_index);
    h->body_binary += h->element_count * h->entry_binary;
    h->body_ascii += h->element_count * h->entry_ascii;
    h->element_count = h->entry_binary = h->entry_ascii = 0;
    return SKIN_OK;
}

/* The counts must fit the bytes after the header: OpenMesh reserves memory for what they
 * claim before it reads a value (a 100-byte file could ask for gigabytes). */
static skin_result_t scan_ply_body_size(skin_context_t *ctx, const char *path, scan_reader_t *r,
                                        scan_ply_header_t *h, const skin_mesh_scan_t *scan)
{
    skin_result_t rc = scan_ply_close_element(ctx, path, r, h);
    if (rc != SKIN_OK)
        return rc;
    long here = ftell(r->file);
    struct stat st;
    if (here < 0 || fstat(fileno(r->file), &st) != 0)
        return skin_error(ctx, SKIN_ERR_IO, "%s: cannot tell its size", path);
    uint64_t left = st.st_size > here ? (uint64_t)(st.st_size - here) : 0;
    /* ASCII: the last value may end the file without a separator */
    uint64_t need = h->ascii ? (h->body_ascii ? h->body_ascii - 1 : 0) : h->body_binary;
    if (need > left)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                          "%s: PLY header lists %u vertices and %u faces, more than the %llu bytes after it can hold",
                          path, scan->vertex_count, scan->face_count, (unsigned long long)left);
    return SKIN_OK;
}

static skin_result_t scan_ply_header_line(skin_context_t *ctx, const char *path, const scan_reader_t *r,
                                          const char *s, scan_ply_header_t *h, skin_mesh_scan_t *scan)
{
    skin_result_t rc = scan_ply_grammar(ctx, path, r, s, h->element_index);
    if (rc != SKIN_OK)
        return rc;
    if (strncmp(s, "format", 6) == 0) {
        h->ascii = strstr(s, "ascii") != NULL;
        h->format_seen = 1;
    } else if (strncmp(s, "element", 7) == 0) {
        const char *name = scan_skip_space(s + 7);
        const char *count = name;
        while (*count && !isspace((unsigned char)*count))
            count++;
        h->in_vertex = strncmp(name, "vertex", 6) == 0 && isspace((unsigned char)name[6]);
        h->in_face = strncmp(name, "face", 4) == 0 && isspace((unsigned char)name[4]);
        uint32_t n = 0;
        if (!scan_count(count, &n))
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: malformed element count", path, r->number);
        rc = scan_ply_close_element(ctx, path, r, h);
        if (rc != SKIN_OK)
            return rc;
        h->element_count = n;
        if ((h->in_vertex && scan->vertices_known) || (h->in_face && scan->faces_known))
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: a second PLY %s element", path, r->number,
                              h->in_vertex ? "vertex" : "face");
        if (h->in_vertex) {
            scan->vertex_count = n;
            scan->vertices_known = 1;
            h->vertex_first = h->element_index == 0;
        } else if (h->in_face) {
            scan->face_count = n;
            scan->faces_known = 1;
            h->face_simple = h->element_index == 1 && h->vertex_first;
        }
        h->element_index++;
    } else if (strncmp(s, "property", 8) == 0) {
        char copy[512], *w[8];
        int words = scan_ply_words(s, copy, sizeof copy, w);
        int list = words == 5; /* the grammar allows "property TYPE NAME" and "property list COUNT TYPE NAME" */
        /* OpenMesh sizes a list by its count before reading it: 4 billion entries from a 32-bit count */
        if (list && scan_ply_type(w[2], strlen(w[2])) > 2)
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: PLY list counts wider than 16 bits are not read (use "
                              "uchar or ushort)", path, r->number);
        h->entry_binary += (uint64_t)scan_ply_type(w[list ? 2 : 1], strlen(w[list ? 2 : 1]));
        h->entry_ascii += 2;
        if (h->in_vertex && h->vertex_scalars >= 0)
            h->vertex_scalars = list ? -1 : h->vertex_scalars + 1;
        if (h->in_face && (++h->face_properties > 1 || !list))
            h->face_simple = 0;
    }
    return SKIN_OK;
}

static skin_result_t scan_ply(skin_context_t *ctx, const char *path, scan_reader_t *r, skin_mesh_scan_t *scan)
{
    scan_ply_header_t h;
    memset(&h, 0, sizeof h);
    if (!scan_next_line(r) || strncmp(r->text, "ply", 3) != 0)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: not a PLY file (no 'ply' header)", path);
    int ended = 0;
    while (!ended && scan_next_line(r)) {
        const char *s = scan_skip_space(r->text);
        ended = strncmp(s, "end_header", 10) == 0;
        if (ended && s[10] && !isspace((unsigned char)s[10]))
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: malformed PLY header line", path, r->number);
        skin_result_t rc = ended ? SKIN_OK : scan_ply_header_line(ctx, path, r, s, &h, scan);
        if (rc != SKIN_OK)
            return rc;
    }
    if (!ended)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: PLY header has no end_header", path);
    if (!h.format_seen) /* OpenMesh loops on a header without one */
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: PLY header has no format line", path);
    skin_result_t sized = scan_ply_body_size(ctx, path, r, &h, scan);
    if (sized != SKIN_OK)
        return sized;
    if (!h.ascii)
        return SKIN_OK; /* binary: counted from the header only (list counts are at most 16 bits) */
    /* ASCII is a stream of numbers to OpenMesh: every value must be checked here, which this
     * scan does for the layout every exporter writes */
    if (!h.vertex_first || h.vertex_scalars < 3 || !h.face_simple || h.element_index != 2)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                          "%s: ASCII PLY is read as a vertex element of scalars (x, y, z, ...) then a face element "
                          "holding only its index list (use binary PLY or OBJ for other layouts)", path);
    skin_result_t rc = scan_vertex_lines(ctx, path, r, scan->vertex_count, h.vertex_scalars, 1);
    if (rc == SKIN_OK && h.face_simple) {
        rc = scan_face_lines(ctx, path, r, scan->face_count, scan->vertex_count, scan);
        scan->faces_inspected = rc == SKIN_OK;
    }
    return rc;
}

/* ---------------------------------------------------------------- entry */

static const char *scan_extension(const char *path)
{
    const char *dot = strrchr(path, '.');
    const char *slash = strrchr(path, '/');
    return (dot && (!slash || dot > slash)) ? dot + 1 : "";
}

skin_result_t skin_mesh_scan_file(skin_context_t *ctx, const char *path, skin_mesh_scan_t *scan)
{
    memset(scan, 0, sizeof *scan);
    const char *ext = scan_extension(path);
    int obj = strcasecmp(ext, "obj") == 0, off = strcasecmp(ext, "off") == 0, ply = strcasecmp(ext, "ply") == 0;
    if (!obj && !off && !ply)
        return SKIN_OK;
    scan_reader_t r;
    memset(&r, 0, sizeof r);
    r.file = fopen(path, "rb");
    if (!r.file)
        return skin_error(ctx, SKIN_ERR_NOT_FOUND, "%s: cannot open: %s", path, strerror(errno));
    skin_result_t rc = obj ? scan_obj(ctx, path, &r, scan) : off ? scan_off(ctx, path, &r, scan)
                                                                 : scan_ply(ctx, path, &r, scan);
    if (rc == SKIN_OK && ferror(r.file))
        rc = skin_error(ctx, SKIN_ERR_IO, "%s: read error", path);
    if (rc == SKIN_OK && r.control_line)
        rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%lu: a NUL or control byte in a text line", path,
                        r.control_line);
    free(r.text);
    fclose(r.file);
    return rc;
}
