/*
 * medium.h — participating media as the tracking estimators see them (SPEC §5, §6).
 *
 * A medium answers two questions, and nothing else:
 *   (a) the coefficients at a point: sigma_a, sigma_s per channel, the Henyey-Greenstein
 *       g, and which region (layer) the point is in — skin_medium_sample_point();
 *   (b) a majorant iterator along a ray segment [t_min, t_max]:
 *       skin_medium_majorants_init(&it, medium, origin, dir, t_min, t_max), then
 *       skin_medium_majorants_next(&it, &seg) yields {t0, t1, sigma_maj, sigma_min} until
 *       it returns 0. The segments tile [t_min, t_max] exactly: the first starts at t_min,
 *       each starts where the previous ended, the last ends at t_max, none is empty.
 *       Inside a segment sigma_min <= sigma_t(x) <= sigma_maj per channel.
 *       (The model is pbrt-v4's majorant iterators; the walker is in tracking.h.)
 *
 * Units. Coefficients are per unit length of the ray parameter: directions are unit
 * vectors, so t is a length in scene units and sigma is per scene unit. The host converts
 * the biophysical model's mm⁻¹ at commit time (sigma_scene = sigma_mm × unit_mm, where
 * unit_mm is how many millimetres one scene unit is); nothing here knows about mm.
 *
 * Media (an enum plus a union, so the kernel switches instead of calling through pointers):
 *   HOMOGENEOUS      one set of coefficients everywhere; the iterator yields one segment.
 *   LAYERED          a plane-parallel stack of up to SKIN_MEDIUM_MAX_LAYERS homogeneous
 *                    layers along z. Layer i lies between z_top and z_bottom (z_top >
 *                    z_bottom; depth goes to negative z, the stack's top is usually z = 0);
 *                    layers are listed top to bottom and do not overlap; the last may be
 *                    semi-infinite (z_bottom = -INFINITY). Outside the layers is vacuum.
 *                    The iterator yields one segment per region crossed (layer or vacuum
 *                    gap) with the layer's exact sigma_t as majorant and minorant, so delta
 *                    tracking in it makes no null collisions.
 *   PIECEWISE_TEST   test-only heterogeneous medium: a layered stack whose density inside
 *                    each finite layer is a linear ramp in z, 1 at z_top and
 *                    1 + density_ramp at z_bottom, scaling both sigma_a and sigma_s. The
 *                    segment majorant is the maximum over the layer, the minorant the
 *                    minimum, so null collisions happen and the optical depth along any
 *                    line has a closed form (length × sigma × density at the mid-point z).
 *   VOXEL            the skin's two layers from NanoVDB grids (skin/voxel.h): region 0 is
 *                    the epidermis (sdf > -t), 1 the dermis; coefficients from the
 *                    trilinearly sampled grids. The iterator is a DDA over the volume's
 *                    coarse majorant grid, one segment per block crossed (region 0 or 1
 *                    where the block is one layer, _UNKNOWN where it holds both), with
 *                    exterior segments outside the blocks. The medium points at a volume
 *                    built on the host (skin/voxel_volume.h), which must outlive it;
 *                    sample_point uses a fresh read-accessor cache per call (callers that
 *                    keep one across calls use skin_voxel_coefficients directly).
 *   UV               one layer (epidermis or dermis) of a skin object in uv mode (skin/uv.h):
 *                    coefficients from the coefficient texture through two Embree casts to
 *                    the layer boundary and the corrected Eq. 8 lerp; region = the layer. The
 *                    iterator yields one segment with the layer's σt bounds over the texture
 *                    (as HOMOGENEOUS does). The medium points at a host-built volume
 *                    (skin/uv_volume.h), which must outlive it; every lookup casts
 *                    SKIN_UV_CASTS_PER_LOOKUP rays (skin_medium_lookup_casts).
 *
 * Global-majorant mode (skin_medium_t.global_majorant = 1, set before commit): the
 * iterator yields one segment across the medium's whole extent with the medium-wide
 * maximum (and minimum) coefficients, vacuum segments outside it — for comparing local
 * against global majorants (SPEC §6). VOXEL: one segment across the majorant domain with
 * the maximum over its blocks, exterior segments outside it. UV: the maximum (and minimum)
 * over both layers of the skin object, so both layer media share one majorant.
 *
 * Lifetime: fill a skin_medium_t with one of the skin_medium_init_* functions, optionally
 * set global_majorant, then skin_medium_commit() (validates, computes the medium-wide
 * extremes) and treat it as read-only. It owns no memory (layers are stored by value);
 * an iterator points at its medium, which must outlive it.
 */
#ifndef SKIN_MEDIUM_H
#define SKIN_MEDIUM_H

#include "skin/compat.h"
#include "skin/vecmath.h"
#include "skin/guide.h"
#include "skin/uv.h"
#include "skin/voxel.h"

SKIN_EXTERN_C_BEGIN

#define SKIN_MEDIUM_MAX_LAYERS 4

/* Region ids a point or segment can carry besides a layer index (0 = top layer). */
#define SKIN_MEDIUM_REGION_VACUUM (-1)  /* outside every layer: zero coefficients */
#define SKIN_MEDIUM_REGION_UNKNOWN (-2) /* not known here: look it up from the position */

/* Bytes of iterator state reserved for the voxel DDA. */
#define SKIN_MAJORANT_ITER_RESERVED 256

typedef enum skin_medium_type {
    SKIN_MEDIUM_HOMOGENEOUS = 0,
    SKIN_MEDIUM_LAYERED = 1,
    SKIN_MEDIUM_PIECEWISE_TEST = 2,
    SKIN_MEDIUM_VOXEL = 3,
    SKIN_MEDIUM_UV = 4
} skin_medium_type_t;

/* Coefficients at one point. */
typedef struct skin_medium_coefficients {
    skin_rgb_t sigma_a; /* absorption, per scene unit */
    skin_rgb_t sigma_s; /* scattering, per scene unit */
    float g;            /* Henyey-Greenstein anisotropy, (-1, 1) */
    int region;         /* layer index (0 = top), or SKIN_MEDIUM_REGION_VACUUM */
} skin_medium_coefficients_t;

/* One layer of a LAYERED or PIECEWISE_TEST stack. */
typedef struct skin_medium_layer {
    float z_top;          /* upper face, scene units */
    float z_bottom;       /* lower face, < z_top; -INFINITY: semi-infinite (last layer only) */
    skin_rgb_t sigma_a;   /* absorption at density 1, per scene unit */
    skin_rgb_t sigma_s;   /* scattering at density 1, per scene unit */
    float g;              /* Henyey-Greenstein anisotropy, (-1, 1) */
    float density_ramp;   /* PIECEWISE_TEST: density 1 at z_top, 1 + ramp at z_bottom (>= -1);
                             must be 0 for LAYERED and for a semi-infinite layer */
} skin_medium_layer_t;

typedef struct skin_medium_homogeneous {
    skin_rgb_t sigma_a; /* per scene unit */
    skin_rgb_t sigma_s; /* per scene unit */
    float g;            /* Henyey-Greenstein anisotropy */
    skin_guide_t guide; /* Dwivedi guiding for the channels' highest albedo (commit; guide.h) */
} skin_medium_homogeneous_t;

typedef struct skin_medium_layered {
    skin_medium_layer_t layer[SKIN_MEDIUM_MAX_LAYERS]; /* top to bottom */
    int count;                                         /* 1..SKIN_MEDIUM_MAX_LAYERS */
} skin_medium_layered_t;

typedef struct skin_medium_voxel {
    const skin_voxel_volume_t *volume; /* not owned; outlives the medium */
} skin_medium_voxel_t;

typedef struct skin_medium_uv {
    const skin_uv_volume_t *volume; /* not owned; outlives the medium */
    int layer;                      /* SKIN_UV_EPIDERMIS or SKIN_UV_DERMIS */
} skin_medium_uv_t;

typedef struct skin_medium {
    skin_medium_type_t type;
    int global_majorant;        /* non-zero: one segment with the medium-wide extremes */
    int committed;              /* set by skin_medium_commit() once valid */
    skin_rgb_t sigma_maj_global; /* medium-wide max of sigma_t per channel (commit) */
    skin_rgb_t sigma_min_global; /* medium-wide min of sigma_t inside its extent (commit) */
    union {
        skin_medium_homogeneous_t homogeneous;
        skin_medium_layered_t layered; /* LAYERED and PIECEWISE_TEST */
        skin_medium_voxel_t voxel;     /* VOXEL */
        skin_medium_uv_t uv;           /* UV */
    } data;
} skin_medium_t;

/* A piece of the ray with bounds on sigma_t = sigma_a + sigma_s over it. */
typedef struct skin_majorant_segment {
    float t0, t1;         /* ray-parameter interval, t0 < t1 (t1 may be +INFINITY) */
    skin_rgb_t sigma_maj; /* per channel: >= sigma_t everywhere on (t0, t1) */
    skin_rgb_t sigma_min; /* per channel: <= sigma_t everywhere on (t0, t1) (a control) */
    int region;           /* layer index, SKIN_MEDIUM_REGION_VACUUM, or _UNKNOWN (global) */
} skin_majorant_segment_t;

/* Iterator state of the plane-parallel media: the z planes the ray crosses. */
typedef struct skin_majorant_stack_state {
    float plane[2 * SKIN_MEDIUM_MAX_LAYERS]; /* z of each face, top to bottom */
    int plane_count;                         /* 2 × layers (2 in global mode) */
    int region;                              /* 0 above plane[0]; r between plane[r-1], plane[r] */
    int step;                                /* +1 ray goes down (dir.z < 0), -1 up, 0 parallel */
    float origin_z, dir_z;                   /* the ray's z components */
} skin_majorant_stack_state_t;

typedef struct skin_majorant_iter {
    const skin_medium_t *medium; /* not owned; outlives the iterator */
    float t;                     /* start of the next segment */
    float t_max;                 /* end of the ray segment */
    int done;                    /* non-zero once [t_min, t_max] is exhausted */
    union {
        skin_majorant_stack_state_t stack;                  /* LAYERED, PIECEWISE_TEST, global */
        skin_voxel_dda_t voxel;                             /* VOXEL: the block DDA */
        unsigned char reserved[SKIN_MAJORANT_ITER_RESERVED]; /* sizes the union */
    } state;
} skin_majorant_iter_t;

/* ---------------------------------------------------------------- building */

/* A homogeneous medium (uncommitted). */
void skin_medium_init_homogeneous(skin_medium_t *m, skin_rgb_t sigma_a, skin_rgb_t sigma_s, float g);

/* A LAYERED stack (or PIECEWISE_TEST when `type` says so) of `count` layers, copied. */
void skin_medium_init_layered(skin_medium_t *m, skin_medium_type_t type, const skin_medium_layer_t *layers,
                              int count);

/* A VOXEL medium over a host-built volume (uncommitted; the volume is not copied). */
void skin_medium_init_voxel(skin_medium_t *m, const skin_voxel_volume_t *volume);

/* A UV medium: layer `layer` (SKIN_UV_EPIDERMIS or _DERMIS) of a host-built volume (uncommitted). */
void skin_medium_init_uv(skin_medium_t *m, const skin_uv_volume_t *volume, int layer);

/*
 * Validate and compute the medium-wide extremes. Returns NULL when the medium is valid
 * (and marks it committed), or a short reason ("layer faces out of order", ...) which the
 * host turns into an error naming the scene file. Tracking asserts a committed medium.
 */
const char *skin_medium_commit(skin_medium_t *m);

/* ---------------------------------------------------------------- queries */

/*
 * Coefficients at p. `region_hint` is the region of the majorant segment p was found in
 * (skin_majorant_segment_t.region) or SKIN_MEDIUM_REGION_UNKNOWN; a layer index is trusted
 * without looking at p, so points on a face stay with the segment's layer.
 */
void skin_medium_sample_point(const skin_medium_t *m, skin_vec3_t p, int region_hint,
                              skin_medium_coefficients_t *out);

/* The region containing p: a layer index or SKIN_MEDIUM_REGION_VACUUM (faces: z_top is in). */
int skin_medium_region(const skin_medium_t *m, skin_vec3_t p);

/* Ray casts one skin_medium_sample_point call makes (UV: SKIN_UV_CASTS_PER_LOOKUP; others 0). */
int skin_medium_lookup_casts(const skin_medium_t *m);

/* Start iterating majorant segments over [t_min, t_max] along origin + t dir (|dir| = 1). */
void skin_medium_majorants_init(skin_majorant_iter_t *it, const skin_medium_t *m, skin_vec3_t origin,
                                skin_vec3_t dir, float t_min, float t_max);

/* The next segment: returns 1 and fills *seg, or 0 once the interval is exhausted. */
int skin_medium_majorants_next(skin_majorant_iter_t *it, skin_majorant_segment_t *seg);

SKIN_EXTERN_C_END

#endif
