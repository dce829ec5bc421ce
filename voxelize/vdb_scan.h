/*
 * vdb_scan.h — the bounds-checked walk of a .vdb file that runs before OpenVDB reads it
 * (vdb_scan.cpp), for voxelize/vdb_adapter.cpp only.
 *
 * OpenVDB sizes strings, tables and compressed chunks by what the file states and
 * allocates before it reads (a 300 KB file whose blosc chunk states 2^59 bytes, found by
 * fuzz_vdb). skin_vdb_scan_file walks the whole file as OpenVDB 10 will read it: header,
 * file metadata, every grid descriptor, and per grid its compression flags, metadata,
 * transform, topology (root tiles and children, internal and leaf masks, the internal
 * nodes' compressed values) and buffers (each leaf's compressed values). Every length,
 * count and offset must fit in the bytes left (in the file, or in the grid's span between
 * its offsets); each compressed chunk's int64 size prefix must be what OpenVDB will
 * expect (a negative size: exactly the uncompressed bytes; a blosc chunk: its own header's
 * sizes agree); the topology must end at the grid's buffer offset and the buffers at its
 * end offset — so OpenVDB reads exactly the bytes the walk checked. Anything else is
 * refused with one line naming the file, SKIN_ERR_BAD_INPUT.
 *
 * What it walks: OpenVDB file formats 222-224 with grid offsets (what io::File writes
 * since OpenVDB 2.0), trees of the standard 5-4-3 configuration holding float, double,
 * int32, int64, vec3i, vec3s, vec3d, bool or mask values (half-float storage included).
 * Point grids and older formats are refused: skinvdb reads voxel grids.
 */
#ifndef SKIN_VDB_SCAN_H
#define SKIN_VDB_SCAN_H

#include "skin/context.h"

SKIN_EXTERN_C_BEGIN

/* SKIN_OK when OpenVDB may read `path`; the caller has called openvdb::initialize() (the
 * walk asks OpenVDB's registries how large the metadata and transforms it knows are). */
skin_result_t skin_vdb_scan_file(skin_context_t *ctx, const char *path);

SKIN_EXTERN_C_END

#endif
