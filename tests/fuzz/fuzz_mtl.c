/* fuzz_mtl.c — a material library (.mtl) on arbitrary bytes, as an OBJ references it: a
 * good textured cube whose `mtllib` names the input and whose faces switch materials with
 * `usemtl`, loaded as `render` and `voxelize` load meshes (pre-scan, OpenMesh, which reads
 * the .mtl whole, then welding and checks). skinvdb uses nothing of the .mtl; what matters
 * is that no byte of it makes OpenMesh misbehave. */
#include "fuzz.h"
#include "skin/mesh.h"

static const char cube[] = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                           "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                           "usemtl skin\nf 1/1 4/4 3/3 2/2\nf 5/1 6/2 7/3 8/4\nf 1/1 2/2 6/3 5/4\n"
                           "usemtl other\nf 4/1 8/4 7/3 3/2\nf 1/1 5/2 8/3 4/4\nf 2/1 3/2 7/3 6/4\n";

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char mtl[512], obj[512];
    if (skin_fuzz_temp_file(data, size, ".mtl", mtl, sizeof mtl) != 0)
        return 0;
    const char *slash = strrchr(mtl, '/');
    char text[sizeof cube + 600];
    int n = snprintf(text, sizeof text, "mtllib %s\n%s", slash ? slash + 1 : mtl, cube);
    if (skin_fuzz_temp_file((const uint8_t *)text, (size_t)n, ".obj", obj, sizeof obj) != 0) {
        unlink(mtl);
        return 0;
    }
    skin_context_t ctx;
    memset(&ctx, 0, sizeof ctx);
    ctx.quiet = 1;
    skin_mesh_t mesh;
    if (skin_mesh_load(&ctx, obj, 0, &mesh, NULL) == SKIN_OK) {
        if (mesh.vertex_count == 0 || mesh.triangle_count != 12)
            abort(); /* the cube is the cube whatever its materials say */
        (void)skin_mesh_check_closed(&ctx, obj, &mesh, 0);
        skin_mesh_destroy(&mesh);
    } else if (ctx.message[0] == '\0' || strchr(ctx.message, '\n')) {
        abort();
    }
    unlink(obj);
    unlink(mtl);
    return 0;
}
