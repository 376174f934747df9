"""Writes lowpoly.json and rigged.json beside this file, built from scratch in
Blender 3.4 headless (nothing downloaded; CC0, made for this benchmark):

    blender -b --factory-startup --python bench/models/blender_models.py

- lowpoly.json: a chess rook lathed from a profile with 12 segments (< 1,000 vertices).
- rigged.json: a four-legged creature grown with the Skin modifier from a stick
  skeleton, subdivided once, with an armature made from the skin (one bone per
  edge) and automatic weights; written in its rest pose, positions plus the
  skinIndex / skinWeight attributes (four bones per vertex) and the bones, as a
  three.js BufferGeometry JSON.  The server reads only the positions and index.
"""

import json
import os

import bmesh
import bpy

HERE = os.path.dirname(os.path.abspath(__file__))


def clear():
    bpy.ops.object.select_all(action="SELECT")
    bpy.ops.object.delete()


def triangles(obj):
    """(positions, index) of the evaluated mesh, triangulated."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    mesh = obj.evaluated_get(depsgraph).to_mesh()
    bm = bmesh.new()
    bm.from_mesh(mesh)
    bmesh.ops.triangulate(bm, faces=bm.faces)
    bm.verts.ensure_lookup_table()
    positions = [round(c, 5) for v in bm.verts for c in (v.co.x, v.co.z, -v.co.y)]  # Y up
    index = [v.index for f in bm.faces for v in f.verts]
    bm.free()
    return positions, index


def geometry(positions, index, extra=None, **more):
    attributes = {"position": {"itemSize": 3, "type": "Float32Array", "array": positions, "normalized": False}}
    attributes.update(extra or {})
    return {
        "metadata": {"version": 4.7, "type": "BufferGeometry", "generator": "bench/models/blender_models.py"},
        "type": "BufferGeometry",
        "data": {"attributes": attributes, "index": {"type": "Uint32Array", "array": index}},
        **more,
    }


def rook():
    clear()
    profile = [(0.0, 0.0), (1.0, 0.0), (1.0, 0.25), (0.8, 0.35), (0.6, 0.5), (0.55, 1.6), (0.75, 1.75),
               (0.75, 2.2), (0.6, 2.2), (0.6, 2.0), (0.0, 2.0)]
    mesh = bpy.data.meshes.new("rook")
    mesh.from_pydata([(r, 0.0, h) for r, h in profile], [(k, k + 1) for k in range(len(profile) - 1)], [])
    obj = bpy.data.objects.new("rook", mesh)
    bpy.context.collection.objects.link(obj)
    screw = obj.modifiers.new("lathe", "SCREW")
    screw.steps = screw.render_steps = 12
    screw.use_merge_vertices = True
    positions, index = triangles(obj)
    print("lowpoly", len(positions) // 3, "vertices")
    assert len(positions) // 3 < 1000
    with open(os.path.join(HERE, "lowpoly.json"), "w") as out:
        json.dump(geometry(positions, index), out)


def creature():
    clear()
    # A stick skeleton (Blender coordinates, Z up): spine, neck, head, tail, four legs.
    points = [(0, -1.2, 1.6), (0, 0, 1.7), (0, 1.2, 1.6), (0, 1.8, 2.3), (0, 2.4, 2.5),  # 0-4 spine to head
              (0, -2.2, 1.9),  # 5 tail
              (0.5, -1.2, 0.8), (0.5, -1.2, 0.0), (-0.5, -1.2, 0.8), (-0.5, -1.2, 0.0),  # hind legs
              (0.5, 1.2, 0.8), (0.5, 1.2, 0.0), (-0.5, 1.2, 0.8), (-0.5, 1.2, 0.0)]  # fore legs
    edges = [(0, 1), (1, 2), (2, 3), (3, 4), (0, 5), (0, 6), (6, 7), (0, 8), (8, 9), (2, 10), (10, 11), (2, 12), (12, 13)]
    mesh = bpy.data.meshes.new("creature")
    mesh.from_pydata(points, edges, [])
    obj = bpy.data.objects.new("creature", mesh)
    bpy.context.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    skin = obj.modifiers.new("skin", "SKIN")
    radii = {0: 0.55, 1: 0.6, 2: 0.55, 3: 0.3, 4: 0.4, 5: 0.12}
    for k, vertex in enumerate(mesh.skin_vertices[0].data):
        r = radii.get(k, 0.18)
        vertex.radius = (r, r)
    mesh.skin_vertices[0].data[0].use_root = True
    bpy.ops.object.skin_armature_create(modifier="skin")
    armature = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    sub = obj.modifiers.new("smooth", "SUBSURF")
    sub.levels = sub.render_levels = 1
    # The skin's armature deforms the mesh by the skeleton's vertex groups.
    bpy.ops.object.modifier_apply(modifier="skin")
    bpy.ops.object.modifier_apply(modifier="smooth")
    positions, index = triangles(obj)
    groups = {g.index: g.name for g in obj.vertex_groups}
    bones = [b.name for b in armature.data.bones]
    bone_index = {name: k for k, name in enumerate(bones)}
    skin_index, skin_weight = [], []
    for v in obj.data.vertices:
        weights = sorted(((g.weight, bone_index.get(groups[g.group], 0)) for g in v.groups), reverse=True)[:4]
        weights += [(0.0, 0)] * (4 - len(weights))
        total = sum(w for w, _ in weights) or 1.0
        skin_index += [b for _, b in weights]
        skin_weight += [round(w / total, 4) for w, _ in weights]
    extra = {
        "skinIndex": {"itemSize": 4, "type": "Uint16Array", "array": skin_index, "normalized": False},
        "skinWeight": {"itemSize": 4, "type": "Float32Array", "array": skin_weight, "normalized": False},
    }
    rig = [{"name": b.name, "parent": bone_index[b.parent.name] if b.parent else -1,
            "head": [round(c, 4) for c in (b.head_local.x, b.head_local.z, -b.head_local.y)]}
           for b in armature.data.bones]
    print("rigged", len(positions) // 3, "vertices", len(bones), "bones")
    with open(os.path.join(HERE, "rigged.json"), "w") as out:
        json.dump(geometry(positions, index, extra, userData={"bones": rig, "pose": "rest"}), out)


rook()
creature()
