# Cycles beside skinvdb: the noise bench's scenes (tools/bench_noise.sh), matched to
# skinvdb's default skin as far as Cycles' random walk allows.
#
#   blender -b --factory-startup --python tools/cycles/skin.py -- \
#       --light sky|sun|env [--env MAP.exr] [--mesh head.obj --camera F:T:FOV --radius-scale S] \
#       --spp N --seed S --res W --threads T -o out.exr
#
# Coordinates: the command line takes skinvdb's (+y up), as in the bench's scene files;
# they are turned into Blender's +z-up frame by (x, y, z) -> (x, -z, y), the same turn
# Blender's OBJ importer gives a +y-up file. Default
# scene: skinvdb's sphere in its own units (1 unit = 10 mm), radius 1 (10 mm) seen from 5
# units (50 mm), vertical field of view 30 degrees. Lights: a uniform white sky (radiance
# 1); a sun of irradiance 3 along (-0.5, -0.5, -0.7) plus a sky of 0.1; or an
# equirectangular map in skinvdb's convention (light.h: +y up, the map's centre along -z;
# nearest-texel lookups), which Cycles' +z-up mapping reads through a fixed rotation. The material is the Principled BSDF with random-walk subsurface scattering:
# subsurface colour = skinvdb's slab Rd of the default skin (0.495, 0.207, 0.129), radius
# = the dermis mean free path 1 / sigma_t (0.337, 0.210, 0.115 mm), IOR 1.4, microfacet
# alpha 0.35 (Blender's roughness sqrt(0.35): it squares roughness into alpha; GGX there,
# Beckmann in skinvdb). Cycles' walk is one homogeneous medium with a diffuse exit (no layers, no rough
# refraction out of the skin). The film is transparent so that the EXR's alpha marks the
# object's pixels (skinvdb compare --noise uses it as the mask). Prints one line,
# "cycles_cpu_seconds S", the process CPU time of the render call (scene sync, BVH build
# and the samples), for the efficiency ratio.
import argparse
import math
import sys
import time

import bpy
from mathutils import Matrix, Vector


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


def to_blender(v):
    """skinvdb's +y-up coordinates in Blender's +z-up frame."""
    return Vector((v[0], -v[2], v[1]))


def skin_material():
    mat = bpy.data.materials.new("skin")
    mat.use_nodes = True
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    colour = (0.495, 0.207, 0.129, 1.0)
    bsdf.inputs["Base Color"].default_value = colour
    bsdf.inputs["Subsurface Color"].default_value = colour
    bsdf.inputs["Subsurface"].default_value = 1.0
    bsdf.inputs["Subsurface Radius"].default_value = (0.337, 0.210, 0.115)
    bsdf.inputs["Subsurface IOR"].default_value = 1.4
    bsdf.inputs["Subsurface Anisotropy"].default_value = 0.0
    bsdf.inputs["IOR"].default_value = 1.4
    # Blender's roughness r gives alpha = r^2; skinvdb's roughness is alpha itself.
    bsdf.inputs["Roughness"].default_value = math.sqrt(0.35)
    bsdf.inputs["Specular"].default_value = ((1.4 - 1.0) / (1.4 + 1.0)) ** 2 / 0.08
    bsdf.subsurface_method = "RANDOM_WALK"
    return mat, bsdf


def main():
    a = parse()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    if a.mesh:
        if hasattr(bpy.ops.wm, "obj_import"):
            bpy.ops.wm.obj_import(filepath=a.mesh, forward_axis="NEGATIVE_Z", up_axis="Y")
        else:
            bpy.ops.import_scene.obj(filepath=a.mesh, axis_forward="-Z", axis_up="Y")
        obj = bpy.context.selected_objects[0]
        bpy.context.view_layer.objects.active = obj
        bpy.ops.object.shade_smooth()
    else:
        bpy.ops.mesh.primitive_uv_sphere_add(segments=192, ring_count=96, radius=1.0)
        obj = bpy.context.active_object
        bpy.ops.object.shade_smooth()
    mat, bsdf = skin_material()
    # Subsurface Scale is the 'Subsurface' input times the radius: radius in scene units.
    bsdf.inputs["Subsurface"].default_value = a.radius_scale
    obj.data.materials.clear()
    obj.data.materials.append(mat)

    frm, to, fov = a.camera.split(":")
    frm = to_blender([float(v) for v in frm.split(",")])
    to = to_blender([float(v) for v in to.split(",")])
    cam_data = bpy.data.cameras.new("camera")
    cam_data.sensor_fit = "VERTICAL"
    cam_data.angle = math.radians(float(fov))
    cam = bpy.data.objects.new("camera", cam_data)
    scene.collection.objects.link(cam)
    cam.location = frm
    cam.rotation_euler = (to - frm).to_track_quat("-Z", "Y").to_euler()
    scene.camera = cam

    world = bpy.data.worlds.new("world")
    world.use_nodes = True
    scene.world = world
    nodes, links = world.node_tree.nodes, world.node_tree.links
    bg = nodes["Background"]
    bg.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    bg.inputs["Strength"].default_value = 1.0 if a.light in ("sky", "env") else 0.1
    if a.light == "env":
        # skinvdb looks up d = (x, y, z) at u = 0.5 + atan2(x, -z) / 2pi, v = acos(y) / pi
        # (the map's centre along -z); Cycles reads D at u = 0.5 - atan2(D.y, D.x) / 2pi,
        # elevation asin(D.z) (its centre along +x). So D = (-z, -x, y) of skinvdb's d, and
        # with d = (x_b, z_b, -y_b) of Blender's direction, D = (y_b, -x_b, z_b). Checked by
        # rendering the studio map as a background in both (--show-background).
        coord = nodes.new("ShaderNodeTexCoord")
        mapping = nodes.new("ShaderNodeMapping")
        mapping.vector_type = "VECTOR"
        mapping.inputs["Rotation"].default_value = Matrix(((0, 1, 0), (-1, 0, 0), (0, 0, 1))).to_euler("XYZ")
        tex = nodes.new("ShaderNodeTexEnvironment")
        tex.image = bpy.data.images.load(a.env)
        tex.interpolation = "Closest"
        links.new(coord.outputs["Generated"], mapping.inputs["Vector"])
        links.new(mapping.outputs["Vector"], tex.inputs["Vector"])
        links.new(tex.outputs["Color"], bg.inputs["Color"])
    if a.light == "sun":
        sun_data = bpy.data.lights.new("sun", type="SUN")
        sun_data.energy = 3.0  # irradiance, W/m^2: skinvdb's directional irradiance
        sun_data.angle = 0.0
        sun = bpy.data.objects.new("sun", sun_data)
        scene.collection.objects.link(sun)
        travel = to_blender((-0.5, -0.5, -0.7)).normalized()
        sun.rotation_euler = travel.to_track_quat("-Z", "Y").to_euler()

    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"
    c.samples = a.spp
    c.seed = a.seed
    c.use_adaptive_sampling = False
    c.use_denoising = False
    c.max_bounces = 1024
    c.diffuse_bounces = 1024
    c.glossy_bounces = 1024
    c.transmission_bounces = 1024
    c.transparent_max_bounces = 8
    c.sample_clamp_direct = 0.0
    c.sample_clamp_indirect = 0.0
    c.caustics_reflective = True
    c.caustics_refractive = True
    c.blur_glossy = 0.0
    scene.render.threads_mode = "FIXED"
    scene.render.threads = a.threads
    scene.render.resolution_x = a.res
    scene.render.resolution_y = a.res
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = not a.show_background
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_mode = "RGBA"
    scene.render.image_settings.color_depth = "32"
    scene.render.filepath = a.output
    t0 = time.process_time()
    bpy.ops.render.render(write_still=True)
    print("cycles_cpu_seconds %.3f" % (time.process_time() - t0), flush=True)


main()
