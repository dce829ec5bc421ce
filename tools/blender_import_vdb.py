"""blender_import_vdb.py — a `skinvdb voxelize` result in Blender (Debian's 3.4, headless or not).

  blender -b --factory-startup --python-exit-code 1 --python tools/blender_import_vdb.py -- \\
      head.vdb [--unit-mm U] [--render out.png] [--res N] [--spp N]
      [--seed S] [--threads N] [--json] [--save head.blend] [--density D]
      [--skin --lut skin.lut] [--skinvdb BIN] [--camera F:T:FOV] [--env MAP.exr] [--show-background]

Imports head.vdb as a Volume object with every grid the file holds (sdf, melanin, blend,
hemoglobin, and thickness, oxygenation, ink_r/g/b when voxelize wrote them). The Blender
scene is in metres (Blender's default: 1 Blender unit = 1 m); the object is scaled by
unit_mm / 1000 (unit_mm, the millimetres per scene unit, from the head.nvdb.json sidecar
voxelize writes beside the .vdb, or --unit-mm) and turned from skinvdb's +y-up frame into
Blender's +z-up one as Blender's OBJ importer turns the mesh (forward -Z, up Y), so the mesh
imported at the scale unit_mm / 1000 lands on it. Cycles and Blender's Volume to Mesh
put a grid's voxel at the cell [i, i + 1] x voxel size, half a voxel off OpenVDB's (and
skinvdb's) voxel centres at i x voxel size; the object is moved back by half an sdf voxel,
so the skin surface (sdf = 0) renders where the mesh is. The hemoglobin grid's coarser
voxels stay a quarter of their size off.

Preview material (Principled Volume): a scattering medium of density --density (mm^-1,
default 2) wherever sdf < 0, its colour from the melanin grid (light at 0, dark brown at
0.5). Inside the skin the grids end a little below the dermis band (SPEC §5.3), and Cycles
sees no medium deeper; the preview shows the surface and the melanin, not skin's optics.

--render FILE.png renders a still with Cycles (CPU, --res squared, default 256, --spp,
default 16, --seed, --threads, default 2; a transparent film, or the sky with
--show-background; a uniform white sky, or --env; a camera framing the surface from the
front, +z of skinvdb's frame, or --camera). --json prints one line of JSON on stdout
(among Blender's own lines): file, object, grids, unit_mm, voxel_mm, the object's world
matrix, Blender's bounding box of it in world coordinates (metres; Blender bounds whole
grid nodes, so it is coarse), surface_bounds, the world bounding box of the sdf = 0
surface as Blender renders it (Volume to Mesh of the sdf grid), and with --skin
mesh_bounds, the mesh's. --save writes the scene as a .blend.

--skin (SPEC's model as close as Cycles allows, for putting both renderers side by side):
instead of the volume, the mesh the sidecar names, with the Principled BSDF's random-walk
subsurface scattering (tools/cycles/cycles_skin.py: IOR 1.4, alpha 0.35), colour the
`skinvdb lut forward` decode of the coefficient texture the sidecar names (through --lut,
run by --skinvdb, default skinvdb on PATH, else build/skinvdb of this checkout), radius the
dermis mean free path 1 / (mu_a + mu_s) at the texture's mean coefficients (`skinvdb bio`;
the means are the grids' backgrounds). --camera F:T:FOV and --env MAP take skinvdb's
terms (a scene file's camera from, to and fov; an environment map read as skinvdb reads
it; default: the front camera and the white sky). Cycles' walk is one homogeneous medium
with a diffuse exit: no epidermis over a dermis, no rough refraction out, no total internal
reflection (README: Blender).

Bad input (a missing or unreadable file, not an OpenVDB file, a truncated or corrupt one, no
sdf/melanin/blend/hemoglobin grid, no sidecar and no --unit-mm, a bad option): one line on
stderr, "blender_import_vdb: error: ...", and Blender exits 2. Blender 3.4 itself aborts on
a corrupt .vdb, so the file is read by `skinvdb info` first where a skinvdb is found.
--python-exit-code 1 makes any other failure of the script exit 1 (Blender exits 0 after
a Python exception without it).
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

import bpy
from mathutils import Vector

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "cycles"))
import cycles_skin  # noqa: E402  (tools/cycles/cycles_skin.py)

REQUIRED_GRIDS = ("sdf", "melanin", "blend", "hemoglobin")


def fail(message):
    print("blender_import_vdb: error: " + message, file=sys.stderr, flush=True)
    sys.exit(2)


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line and exit 2, as skinvdb refuses a bad option
        fail(message)


def parse(argv):
    p = Parser(prog="blender_import_vdb.py", add_help=False)
    p.add_argument("vdb")
    p.add_argument("--unit-mm", type=float)
    p.add_argument("--density", type=float, default=2.0)
    p.add_argument("--render")
    p.add_argument("--res", type=int, default=256)
    p.add_argument("--spp", type=int, default=16)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--json", action="store_true")
    p.add_argument("--save")
    p.add_argument("--skin", action="store_true")
    p.add_argument("--lut")
    p.add_argument("--skinvdb")
    p.add_argument("--camera")
    p.add_argument("--env")
    p.add_argument("--show-background", action="store_true")
    a = p.parse_args(argv[argv.index("--") + 1:] if "--" in argv else [])
    for name in ("unit_mm", "density"):
        v = getattr(a, name)
        if v is not None and not (0.0 < v < 1e6):
            fail("--%s: %g is not in (0, 1e6)" % (name.replace("_", "-"), v))
    for name in ("res", "spp", "threads"):
        if not 1 <= getattr(a, name) <= 1 << 16:
            fail("--%s: %d is not in [1, 65536]" % (name, getattr(a, name)))
    if a.render and not a.render.lower().endswith(".png"):
        fail("--render %s: the still is a .png" % a.render)
    if a.skin and not a.lut:
        fail("--skin: needs --lut FILE.lut (the table `lut forward` decodes the coefficients through)")
    a.vdb = os.path.abspath(a.vdb)
    return a


def read_sidecar(vdb_path, unit_mm):
    """The .nvdb.json voxelize writes beside the .vdb (head.vdb -> head.nvdb.json); {} when
    --unit-mm stands in for a missing one."""
    sidecar = os.path.splitext(vdb_path)[0] + ".nvdb.json"
    if not os.path.exists(sidecar):
        if unit_mm is None:
            fail("%s: no sidecar (voxelize writes it beside the .vdb; without it give --unit-mm)" % sidecar)
        return {}
    try:
        with open(sidecar) as f:
            meta = json.load(f)
    except (OSError, ValueError) as e:
        fail("%s: not a readable sidecar: %s" % (sidecar, e))
    if not isinstance(meta, dict) or not isinstance(meta.get("unit_mm"), (int, float)) or not meta["unit_mm"] > 0:
        fail("%s: no positive unit_mm" % sidecar)
    return meta


def check_vdb(path, binary):
    """Refuse what Blender cannot open: Blender 3.4 aborts on an OpenVDB exception while it
    reads a truncated or corrupt file ('Cannot read grid'), so `skinvdb info` reads it first
    when a skinvdb is at hand."""
    if not os.path.isfile(path):
        fail("%s: no such file" % path)
    try:
        with open(path, "rb") as f:
            magic = f.read(8)
    except OSError as e:
        fail("%s: %s" % (path, e.strerror))
    # An OpenVDB file opens with the 64-bit magic 0x56444220 (" BDV" little-endian).
    if len(magic) < 8 or magic[:4] != b"\x20\x42\x44\x56":
        fail("%s: not an OpenVDB file" % path)
    if os.access(binary, os.X_OK):
        run_skinvdb(binary, ["info", path])


def load_volume(path, name):
    volume = bpy.data.volumes.new(name)
    volume.filepath = path
    if not volume.grids.load():
        fail("%s: Blender cannot read it: %s" % (path, volume.grids.error_message or "unknown error"))
    names = [g.name for g in volume.grids]
    missing = [g for g in REQUIRED_GRIDS if g not in names]
    if missing:
        fail("%s: no %s grid (not a skinvdb voxelize output?)" % (path, ", ".join(missing)))
    return volume


def preview_material(name, density_per_m):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    out = nodes.new("ShaderNodeOutputMaterial")
    volume = nodes.new("ShaderNodeVolumePrincipled")
    sdf = nodes.new("ShaderNodeAttribute")
    sdf.attribute_name = "sdf"
    inside = nodes.new("ShaderNodeMath")  # 1 where sdf < 0
    inside.operation = "LESS_THAN"
    inside.inputs[1].default_value = 0.0
    density = nodes.new("ShaderNodeMath")
    density.operation = "MULTIPLY"
    density.inputs[1].default_value = density_per_m
    melanin = nodes.new("ShaderNodeAttribute")
    melanin.attribute_name = "melanin"
    ramp = nodes.new("ShaderNodeMapRange")  # melanin 0 .. 0.5 -> 0 .. 1
    ramp.inputs["From Max"].default_value = 0.5
    colour = nodes.new("ShaderNodeValToRGB")
    colour.color_ramp.elements[0].color = (0.85, 0.65, 0.55, 1.0)
    colour.color_ramp.elements[1].color = (0.25, 0.12, 0.05, 1.0)
    links.new(sdf.outputs["Fac"], inside.inputs[0])
    links.new(inside.outputs[0], density.inputs[0])
    links.new(density.outputs[0], volume.inputs["Density"])
    links.new(melanin.outputs["Fac"], ramp.inputs["Value"])
    links.new(ramp.outputs["Result"], colour.inputs["Fac"])
    links.new(colour.outputs["Color"], volume.inputs["Color"])
    links.new(volume.outputs["Volume"], out.inputs["Volume"])
    return mat


def place(obj, scale, half_voxel):
    """Scale (metres per scene unit), the turn into +z up, and the half-voxel shift back:
    Blender shows the content of scene point p at p + h (h = half a voxel on every axis), so
    the object's origin goes to -R S h."""
    obj.rotation_euler = cycles_skin.TO_BLENDER_EULER
    obj.scale = (scale, scale, scale)
    obj.location = -scale * cycles_skin.to_blender((half_voxel, half_voxel, half_voxel))


def world_bounds(points):
    lo = [min(p[i] for p in points) for i in range(3)]
    hi = [max(p[i] for p in points) for i in range(3)]
    return [lo, hi]


def surface_bounds(obj):
    """World bounding box of the sdf = 0 surface as Blender places it (Volume to Mesh)."""
    carrier = bpy.data.objects.new("sdf_surface", bpy.data.meshes.new("sdf_surface"))
    bpy.context.scene.collection.objects.link(carrier)
    mod = carrier.modifiers.new("sdf_surface", "VOLUME_TO_MESH")
    mod.object = obj
    mod.grid_name = "sdf"
    mod.threshold = 0.0
    mod.resolution_mode = "GRID"
    # The modifier meshes in its own object's space and adds half a voxel along that space's
    # axes (Blender's voxel convention); placed as the volume, that is the volume's space,
    # where Cycles shifts the grids alike.
    carrier.matrix_world = obj.matrix_world
    evaluated = carrier.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    points = [carrier.matrix_world @ v.co for v in mesh.vertices]
    evaluated.to_mesh_clear()
    bpy.data.objects.remove(carrier)
    return world_bounds(points) if points else None


def frame_camera(scene, lo, hi):
    """A camera looking at the box [lo, hi] (world) from the front (skinvdb's +z: Blender's
    -y), 30 degrees of vertical field of view, the box's bounding sphere filling the frame."""
    centre = (Vector(lo) + Vector(hi)) / 2.0
    radius = (Vector(hi) - Vector(lo)).length / 2.0
    distance = radius / math.sin(math.radians(15.0))
    frm = centre + Vector((0.0, -distance, 0.0))
    data = bpy.data.cameras.new("camera")
    data.sensor_fit = "VERTICAL"
    data.angle = math.radians(30.0)
    data.clip_start = 0.01 * distance
    data.clip_end = 10.0 * distance
    cam = bpy.data.objects.new("camera", data)
    scene.collection.objects.link(cam)
    cam.location = frm
    cam.rotation_euler = (centre - frm).to_track_quat("-Z", "Y").to_euler()
    scene.camera = cam


def skinvdb_binary(given):
    if given:
        return given
    for d in os.environ.get("PATH", "").split(os.pathsep):
        if d and os.access(os.path.join(d, "skinvdb"), os.X_OK):
            return os.path.join(d, "skinvdb")
    return os.path.join(HERE, "..", "build", "skinvdb")


def run_skinvdb(binary, args):
    try:
        r = subprocess.run([binary] + args, capture_output=True, text=True)
    except OSError as e:
        fail("%s: cannot run it: %s (give --skinvdb)" % (binary, e.strerror))
    if r.returncode != 0:
        line = (r.stderr.strip().splitlines() or ["exit %d" % r.returncode])[-1]
        if r.returncode == 2:
            fail(line[len("skinvdb: error: "):] if line.startswith("skinvdb: error: ") else line)
        raise RuntimeError("skinvdb %s: %s" % (" ".join(args), line))
    return r.stdout


def sidecar_path_of(meta, key, vdb):
    """A path the sidecar holds, as given to voxelize: relative to where it ran, which is
    unknown here — tried against the current folder, then the .vdb's."""
    p = meta.get(key)
    if not isinstance(p, str) or not p:
        fail("%s.nvdb.json: no %s (--skin needs the sidecar of a voxelize run)" % (os.path.splitext(vdb)[0], key))
    for base in (os.getcwd(), os.path.dirname(vdb)):
        q = os.path.join(base, p)
        if os.path.isfile(q):
            return q
    fail("%s: the sidecar's %s is not found from here or beside the .vdb" % (p, key))


def setup_skin(a, scene, meta, scale, binary):
    """The mesh with Cycles' random-walk skin (see the module's text); the object."""
    mesh_path = sidecar_path_of(meta, "mesh", a.vdb)
    coef_path = sidecar_path_of(meta, "coefficients", a.vdb)
    grids = meta.get("grids", {})
    means = [grids.get(g, {}).get("background") for g in ("melanin", "blend", "hemoglobin")]
    if any(not isinstance(m, (int, float)) for m in means):
        fail("%s.nvdb.json: no melanin/blend/hemoglobin backgrounds (the texture means)" % os.path.splitext(a.vdb)[0])
    bio = json.loads(run_skinvdb(binary, ["bio", "--melanin", repr(means[0]), "--blend", repr(means[1]),
                                          "--hemoglobin", repr(means[2]), "--json"]))
    radius_mm = cycles_skin.dermis_mean_free_path_mm(bio)
    albedo = os.path.join(tempfile.mkdtemp(prefix="blender_import_vdb."), "albedo.exr")
    run_skinvdb(binary, ["lut", "forward", "--lut", a.lut, coef_path, "-o", albedo])
    obj = cycles_skin.import_obj(mesh_path, scale)
    # Radius in mm, Blender units (metres) per mm: 1 / 1000.
    mat = cycles_skin.skin_material("skin", radius_mm, 1e-3, rd_image=albedo)
    bpy.data.images[os.path.basename(albedo)].pack()  # the temporary goes; a --save keeps it
    obj.data.materials.clear()
    obj.data.materials.append(mat)
    print("blender_import_vdb: --skin: %s, colour %s (lut forward), radius %s mm (dermis mean free path at "
          "melanin %.4g, blend %.4g, hemoglobin %.4g)" % (mesh_path, coef_path, ", ".join("%.3f" % r for r in radius_mm),
                                                          *means), flush=True)
    return obj


def main():
    a = parse(sys.argv)
    binary = skinvdb_binary(a.skinvdb)
    check_vdb(a.vdb, binary)
    meta = read_sidecar(a.vdb, a.unit_mm)
    unit_mm = a.unit_mm or meta["unit_mm"]
    scale = unit_mm / 1000.0  # metres per scene unit
    if bpy.app.background:
        bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    name = os.path.splitext(os.path.basename(a.vdb))[0]
    volume = load_volume(a.vdb, name)
    sdf_grid = [g for g in volume.grids if g.name == "sdf"][0]
    voxel = sdf_grid.matrix_object.to_scale()[0]  # scene units
    obj = bpy.data.objects.new(name, volume)
    scene.collection.objects.link(obj)
    place(obj, scale, voxel / 2.0)
    volume.materials.append(preview_material(name + "_preview", a.density * 1000.0))
    bpy.context.view_layer.update()
    bounds = world_bounds([obj.matrix_world @ Vector(c) for c in obj.evaluated_get(
        bpy.context.evaluated_depsgraph_get()).bound_box])
    grids = [g.name for g in volume.grids]
    print("blender_import_vdb: %s as '%s' (grids: %s), 1 scene unit = %g mm, Blender units: metres"
          % (a.vdb, name, ", ".join(grids), unit_mm), flush=True)
    shown = obj
    if a.skin:
        shown = setup_skin(a, scene, meta, scale, binary)
        obj.hide_render = True
    surface = surface_bounds(obj) if a.json or (a.render and not a.camera) else None
    if a.json:
        print(json.dumps({"file": a.vdb, "object": name, "grids": grids, "unit_mm": unit_mm,
                          "voxel_mm": voxel * unit_mm, "blender_units": "m",
                          "matrix_world": [list(r) for r in obj.matrix_world], "bounds": bounds,
                          "surface_bounds": surface,
                          "mesh_bounds": world_bounds([shown.matrix_world @ v.co for v in shown.data.vertices])
                          if a.skin else None}), flush=True)
    if a.render:
        if a.camera:
            cycles_skin.add_camera(scene, a.camera, scale)
        else:
            frame_camera(scene, *(surface or bounds))
        cycles_skin.set_world(scene, 1.0, a.env)
        cycles_skin.cycles_settings(scene, a.spp, a.seed, a.res, a.threads, os.path.abspath(a.render), "PNG",
                                    transparent=not a.show_background)
        bpy.ops.render.render(write_still=True)
        print("blender_import_vdb: rendered %s (%s, %d spp, %dx%d)" % (a.render, shown.name, a.spp, a.res, a.res),
              flush=True)
    if a.save:
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(a.save))


main()
