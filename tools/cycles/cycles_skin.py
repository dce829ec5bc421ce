# cycles_skin.py — what the Blender scripts share: skinvdb's skin as a Cycles material, the
# turn from skinvdb's +y-up frame into Blender's +z-up one, cameras and lights given in
# skinvdb's terms, and Cycles settings that leave its estimate unbiased. Imported by
# tools/cycles/skin.py (the noise bench's scenes) and tools/blender_import_vdb.py (--skin);
# it needs Blender's bpy, so it runs only inside Blender.
#
# The material is the Principled BSDF with random-walk subsurface scattering, matched to
# skinvdb's two-layer skin as far as one homogeneous medium with a diffuse exit allows:
#   subsurface colour  the skin's diffuse reflectance Rd: the slab's (skinvdb slab, the LUT's
#                      value) — Cycles inverts it to the single-scattering albedo of its walk
#   radius             the dermis mean free path 1 / (mu_a + mu_s) per channel (skinvdb bio):
#                      the epidermis (0.1 mm) is thinner than one free path, so the walk's
#                      length scale is the dermis'
#   IOR 1.4, microfacet alpha 0.35 (Blender's roughness is sqrt(alpha): it squares it; GGX
#   there, Beckmann in skinvdb), specular set from the IOR.
# What Cycles cannot match: no layers (melanin's absorption only through the colour), no
# rough refraction out of the skin (its exit is diffuse), hence no total internal reflection.
import math

import bpy
from mathutils import Matrix, Vector

IOR = 1.4
ROUGHNESS_ALPHA = 0.35
# skinvdb's default skin (melanin 0.02, blend 0.5, hemoglobin 0.025, t = 0.1 mm): its slab Rd
# (`skinvdb slab`) and its dermis mean free path (dermis_mean_free_path_mm of `skinvdb bio --json`).
DEFAULT_RD = (0.495, 0.207, 0.129)
DEFAULT_RADIUS_MM = (0.337, 0.210, 0.115)


def dermis_mean_free_path_mm(bio):
    """1 / (mu_a + mu_s) of the dermis per channel, from `skinvdb bio --json`'s object."""
    return tuple(1.0 / (a + s) for a, s in zip(bio["mu_a_dermis"], bio["mu_s_dermis"]))


def to_blender(v):
    """skinvdb's +y-up coordinates in Blender's +z-up frame: (x, y, z) -> (x, -z, y), the turn
    Blender's OBJ importer gives a +y-up file (forward -Z, up Y): a rotation of +90 degrees
    about x."""
    return Vector((v[0], -v[2], v[1]))


TO_BLENDER_EULER = (math.pi / 2.0, 0.0, 0.0)  # the same turn as an object rotation


def skin_material(name, radius_mm, radius_scale, rd=DEFAULT_RD, rd_image=None):
    """The Principled BSDF skin: subsurface colour rd (an RGB triple) or, with rd_image, an
    image read through the mesh's UVs (linear Rd, e.g. `skinvdb lut forward`'s EXR); radius
    radius_mm in mm, radius_scale Blender units per mm."""
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    bsdf = nodes["Principled BSDF"]
    # Base and subsurface colour alike: Cycles mixes them by the 'Subsurface' input, which
    # here only scales the radius.
    if rd_image is not None:
        tex = nodes.new("ShaderNodeTexImage")
        tex.image = bpy.data.images.load(rd_image)
        tex.image.colorspace_settings.name = "Linear"
        tex.interpolation = "Linear"
        links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
        links.new(tex.outputs["Color"], bsdf.inputs["Subsurface Color"])
    else:
        bsdf.inputs["Base Color"].default_value = (*rd, 1.0)
        bsdf.inputs["Subsurface Color"].default_value = (*rd, 1.0)
    # The radius Cycles walks with is 'Subsurface' x 'Subsurface Radius': radius in mm, the
    # scale to Blender units in 'Subsurface'.
    bsdf.inputs["Subsurface"].default_value = radius_scale
    bsdf.inputs["Subsurface Radius"].default_value = radius_mm
    bsdf.inputs["Subsurface IOR"].default_value = IOR
    bsdf.inputs["Subsurface Anisotropy"].default_value = 0.0
    bsdf.inputs["IOR"].default_value = IOR
    bsdf.inputs["Roughness"].default_value = math.sqrt(ROUGHNESS_ALPHA)
    bsdf.inputs["Specular"].default_value = ((IOR - 1.0) / (IOR + 1.0)) ** 2 / 0.08
    bsdf.subsurface_method = "RANDOM_WALK"
    return mat


def add_camera(scene, spec, scale=1.0):
    """A camera from skinvdb's terms: spec "x,y,z:x,y,z:fov" (from : to : vertical fov in
    degrees, skinvdb's +y-up coordinates in scene units), scale Blender units per scene unit."""
    frm, to, fov = spec.split(":")
    frm = to_blender([float(v) * scale for v in frm.split(",")])
    to = to_blender([float(v) * scale for v in to.split(",")])
    data = bpy.data.cameras.new("camera")
    data.sensor_fit = "VERTICAL"
    data.angle = math.radians(float(fov))
    distance = (to - frm).length
    if distance < 10.0 * data.clip_start:  # a small scene in metres (Blender's clip start: 0.1)
        data.clip_start = 0.01 * distance
    cam = bpy.data.objects.new("camera", data)
    scene.collection.objects.link(cam)
    cam.location = frm
    cam.rotation_euler = (to - frm).to_track_quat("-Z", "Y").to_euler()
    scene.camera = cam
    return cam


def set_world(scene, strength=1.0, env=None):
    """A uniform white sky of radiance strength, or (env) an equirectangular map read as
    skinvdb reads it."""
    world = bpy.data.worlds.new("world")
    world.use_nodes = True
    scene.world = world
    nodes, links = world.node_tree.nodes, world.node_tree.links
    bg = nodes["Background"]
    bg.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    bg.inputs["Strength"].default_value = strength
    if env:
        # skinvdb looks up d = (x, y, z) at u = 0.5 + atan2(x, -z) / 2pi, v = acos(y) / pi
        # (the map's centre along -z; light.h); Cycles reads D at u = 0.5 - atan2(D.y, D.x) / 2pi,
        # elevation asin(D.z) (its centre along +x). So D = (-z, -x, y) of skinvdb's d, and
        # with d = (x_b, z_b, -y_b) of Blender's direction, D = (y_b, -x_b, z_b). Checked by
        # rendering the studio map as a background in both (skin.py --show-background).
        coord = nodes.new("ShaderNodeTexCoord")
        mapping = nodes.new("ShaderNodeMapping")
        mapping.vector_type = "VECTOR"
        mapping.inputs["Rotation"].default_value = Matrix(((0, 1, 0), (-1, 0, 0), (0, 0, 1))).to_euler("XYZ")
        tex = nodes.new("ShaderNodeTexEnvironment")
        tex.image = bpy.data.images.load(env)
        tex.interpolation = "Closest"  # skinvdb's nearest-texel lookups
        links.new(coord.outputs["Generated"], mapping.inputs["Vector"])
        links.new(mapping.outputs["Vector"], tex.inputs["Vector"])
        links.new(tex.outputs["Color"], bg.inputs["Color"])
    return world


def add_sun(scene, travel, irradiance):
    """skinvdb's directional light: travel (the direction light moves along, skinvdb's
    frame), irradiance in W/m^2 (Blender's sun strength is irradiance)."""
    data = bpy.data.lights.new("sun", type="SUN")
    data.energy = irradiance
    data.angle = 0.0
    sun = bpy.data.objects.new("sun", data)
    scene.collection.objects.link(sun)
    sun.rotation_euler = to_blender(travel).normalized().to_track_quat("-Z", "Y").to_euler()
    return sun


def cycles_settings(scene, spp, seed, res, threads, output, file_format="OPEN_EXR", transparent=True):
    """Cycles on the CPU with no bias of its own (no clamping, denoising, adaptive sampling or
    low bounce caps), a square res x res frame, the Standard view transform (the file holds
    the render's own values), written to output."""
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"
    c.samples = spp
    c.seed = seed
    c.use_adaptive_sampling = False
    c.use_denoising = False  # Debian's Blender is built without OpenImageDenoise
    c.max_bounces = 1024
    c.diffuse_bounces = 1024
    c.glossy_bounces = 1024
    c.transmission_bounces = 1024
    c.volume_bounces = 1024
    c.transparent_max_bounces = 8
    c.sample_clamp_direct = 0.0
    c.sample_clamp_indirect = 0.0
    c.caustics_reflective = True
    c.caustics_refractive = True
    c.blur_glossy = 0.0
    scene.render.threads_mode = "FIXED"
    scene.render.threads = threads
    scene.render.resolution_x = res
    scene.render.resolution_y = res
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = transparent
    scene.view_settings.view_transform = "Standard"
    settings = scene.render.image_settings
    settings.file_format = file_format
    settings.color_mode = "RGBA"
    settings.color_depth = "32" if file_format == "OPEN_EXR" else "8"
    scene.render.filepath = output


def import_obj(path, scale=1.0):
    """An OBJ in skinvdb's +y-up frame, turned as to_blender turns points, smooth shaded,
    scale Blender units per scene unit; the imported object."""
    if hasattr(bpy.ops.wm, "obj_import"):
        bpy.ops.wm.obj_import(filepath=path, forward_axis="NEGATIVE_Z", up_axis="Y")
    else:
        bpy.ops.import_scene.obj(filepath=path, axis_forward="-Z", axis_up="Y")
    obj = bpy.context.selected_objects[0]
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.shade_smooth()
    obj.scale = [c * scale for c in obj.scale]
    return obj
