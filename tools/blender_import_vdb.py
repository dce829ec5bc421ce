"""blender_import_vdb.py — look at a `skinvdb voxelize` result in Blender.

Imports head.vdb as a Volume object, scaled so one scene unit is unit_mm millimetres
(Blender works in metres; unit_mm comes from the head.nvdb.json sidecar when present,
else --unit-mm, else 1), and gives it a preview material: density 1 inside the
epidermis shell (-t < sdf < 0, t from the sidecar's thickness_mm), coloured by the
melanin grid (white at 0, dark brown at the largest value). For inspection only; the
renderer reads the .nvdb. Not run in CI.

usage: blender --python tools/blender_import_vdb.py -- head.vdb [--unit-mm 48] [--thickness-mm 0.1]
"""
import json
import os
import sys

import bpy


def parse_args(argv):
    args = argv[argv.index("--") + 1:] if "--" in argv else []
    if not args:
        raise SystemExit("usage: blender --python blender_import_vdb.py -- FILE.vdb [--unit-mm U] [--thickness-mm T]")
    opts = {"path": os.path.abspath(args[0]), "unit_mm": None, "thickness_mm": None}
    i = 1
    while i < len(args):
        key = args[i].lstrip("-").replace("-", "_")
        if key not in ("unit_mm", "thickness_mm") or i + 1 >= len(args):
            raise SystemExit("unknown or incomplete option: " + args[i])
        opts[key] = float(args[i + 1])
        i += 2
    return opts


def read_sidecar(vdb_path):
    """The .nvdb.json that voxelize writes next to the .vdb (head.vdb -> head.nvdb.json)."""
    base, ext = os.path.splitext(vdb_path)
    sidecar = base + ".nvdb.json"
    if os.path.exists(sidecar):
        with open(sidecar) as f:
            return json.load(f)
    return {}


def preview_material(name, thickness_scene):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    out = nodes.new("ShaderNodeOutputMaterial")
    volume = nodes.new("ShaderNodeVolumePrincipled")
    sdf = nodes.new("ShaderNodeAttribute")
    sdf.attribute_name = "sdf"
    melanin = nodes.new("ShaderNodeAttribute")
    melanin.attribute_name = "melanin"
    above = nodes.new("ShaderNodeMath")  # sdf > -t
    above.operation = "GREATER_THAN"
    above.inputs[1].default_value = -thickness_scene
    below = nodes.new("ShaderNodeMath")  # sdf < 0
    below.operation = "LESS_THAN"
    below.inputs[1].default_value = 0.0
    shell = nodes.new("ShaderNodeMath")
    shell.operation = "MULTIPLY"
    ramp = nodes.new("ShaderNodeValToRGB")
    ramp.color_ramp.elements[0].color = (1.0, 1.0, 1.0, 1.0)
    ramp.color_ramp.elements[1].color = (0.25, 0.12, 0.05, 1.0)
    links.new(sdf.outputs["Fac"], above.inputs[0])
    links.new(sdf.outputs["Fac"], below.inputs[0])
    links.new(above.outputs[0], shell.inputs[0])
    links.new(below.outputs[0], shell.inputs[1])
    links.new(shell.outputs[0], volume.inputs["Density"])
    links.new(melanin.outputs["Fac"], ramp.inputs["Fac"])
    links.new(ramp.outputs["Color"], volume.inputs["Color"])
    links.new(volume.outputs["Volume"], out.inputs["Volume"])
    return mat


def main():
    opts = parse_args(sys.argv)
    meta = read_sidecar(opts["path"])
    unit_mm = opts["unit_mm"] or meta.get("unit_mm", 1.0)
    thickness_mm = opts["thickness_mm"] or meta.get("thickness_mm", 0.1)
    volume = bpy.data.volumes.load(opts["path"])
    name = os.path.splitext(os.path.basename(opts["path"]))[0]
    obj = bpy.data.objects.new(name, volume)
    bpy.context.collection.objects.link(obj)
    scale = unit_mm / 1000.0  # scene units -> metres
    obj.scale = (scale, scale, scale)
    volume.materials.append(preview_material(name + "_skin", thickness_mm / unit_mm))
    volume.grids.load()
    grids = ", ".join(g.name for g in volume.grids)
    print("blender_import_vdb: %s as '%s' (grids: %s), 1 scene unit = %g mm" % (opts["path"], name, grids, unit_mm))


main()
