# Cycles beside skinvdb: the noise bench's scenes (tools/bench_noise.sh), matched to
# skinvdb's default skin as far as Cycles' random walk allows.
#
#   blender -b --factory-startup --python tools/cycles/skin.py -- \
#       --light sky|sun|env [--env MAP.exr] [--mesh head.obj --camera F:T:FOV --radius-scale S] \
#       --spp N --seed S --res W --threads T -o out.exr
#
# Coordinates: the command line takes skinvdb's (+y up), as in the bench's scene files;
# they are turned into Blender's +z-up frame as Blender's OBJ importer turns a +y-up file
# (cycles_skin.to_blender). Default scene: skinvdb's sphere in its own units (1 unit =
# 10 mm), radius 1 (10 mm) seen from 5 units (50 mm), vertical field of view 30 degrees.
# Lights: a uniform white sky (radiance 1); a sun of irradiance 3 along (-0.5, -0.5, -0.7)
# plus a sky of 0.1; or an equirectangular map in skinvdb's convention (light.h: +y up, the
# map's centre along -z; nearest-texel lookups), which Cycles' +z-up mapping reads through a
# fixed rotation. The material (tools/cycles/cycles_skin.py, which says what differs from
# skinvdb): the Principled BSDF with random-walk subsurface scattering, colour = skinvdb's
# slab Rd of the default skin (0.495, 0.207, 0.129), radius = its dermis mean free path
# (0.337, 0.210, 0.115 mm), IOR 1.4, alpha 0.35. The film is transparent so that the EXR's
# alpha marks the object's pixels (skinvdb compare --noise uses it as the mask). Prints one
# line, "cycles_cpu_seconds S", the process CPU time of the render call (scene sync, BVH
# build and the samples), for the efficiency ratio.
import argparse
import os
import sys
import time

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cycles_skin  # noqa: E402  (tools/cycles/cycles_skin.py: the material and scene pieces)


def parse():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="skin.py")
    p.add_argument("--light", choices=["sky", "sun", "env"], default="sky")
    p.add_argument("--env", default="", help="the map for --light env")
    p.add_argument("--spp", type=int, default=16)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--res", type=int, default=256)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--mesh", default="", help="an OBJ instead of the sphere (the bench's head)")
    p.add_argument("--camera", default="0,0,5:0,0,0:30",
                   help="from x,y,z : to x,y,z : vertical fov in degrees")
    p.add_argument("--radius-scale", type=float, default=0.1,
                   help="scene units per mm (subsurface radius is given in mm)")
    p.add_argument("--show-background", action="store_true",
                   help="an opaque film (the sky in the image; the noise bench's alpha mask is then gone)")
    p.add_argument("-o", "--output", required=True)
    return p.parse_args(argv)


def main():
    a = parse()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    if a.mesh:
        obj = cycles_skin.import_obj(a.mesh)
    else:
        bpy.ops.mesh.primitive_uv_sphere_add(segments=192, ring_count=96, radius=1.0)
        obj = bpy.context.active_object
        bpy.ops.object.shade_smooth()
    # radius_scale: Blender units (here scene units) per mm of the subsurface radius.
    mat = cycles_skin.skin_material("skin", cycles_skin.DEFAULT_RADIUS_MM, a.radius_scale)
    obj.data.materials.clear()
    obj.data.materials.append(mat)
    cycles_skin.add_camera(scene, a.camera)
    cycles_skin.set_world(scene, 1.0 if a.light in ("sky", "env") else 0.1, a.env if a.light == "env" else None)
    if a.light == "sun":
        cycles_skin.add_sun(scene, (-0.5, -0.5, -0.7), 3.0)
    cycles_skin.cycles_settings(scene, a.spp, a.seed, a.res, a.threads, a.output, transparent=not a.show_background)
    t0 = time.process_time()
    bpy.ops.render.render(write_still=True)
    print("cycles_cpu_seconds %.3f" % (time.process_time() - t0), flush=True)


main()
