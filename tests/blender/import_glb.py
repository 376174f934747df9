"""Run inside Blender: import an animated GLB, print the shape-keyed vertices at given frames.

    blender -b --factory-startup --python import_glb.py -- FILE.glb OUT.json FRAME [FRAME...]

Writes {"fps", "keys", "slider_ranges", "frames": {frame: [[x, y, z], ...]}} with the
evaluated vertices converted back to glTF's Y-up axes.
"""

import json
import sys

import bpy

args = sys.argv[sys.argv.index("--") + 1:]
path, out, frames = args[0], args[1], [float(f) for f in args[2:]]
bpy.ops.wm.read_factory_settings(use_empty=True)
# Debian bookworm's numpy 1.24 breaks the importer's default shading path; SMOOTH avoids it.
bpy.ops.import_scene.gltf(filepath=path, import_shading="SMOOTH")
obj = next(o for o in bpy.data.objects if o.type == "MESH")
keys = obj.data.shape_keys
scene = bpy.context.scene
result = {"fps": scene.render.fps, "keys": len(keys.key_blocks) - 1,
          "slider_ranges": [[k.slider_min, k.slider_max] for k in keys.key_blocks[1:]], "frames": {}}
for frame in frames:
    whole = int(frame // 1)
    scene.frame_set(whole, subframe=frame - whole)
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    # Blender is Z up: (x, y, z)_blender = (x, -z, y)_glTF.
    result["frames"][str(frame)] = [[v.co.x, v.co.z, -v.co.y] for v in mesh.vertices]
    evaluated.to_mesh_clear()
with open(out, "w") as handle:
    json.dump(result, handle)
