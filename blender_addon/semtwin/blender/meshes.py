"""Set-up shapes (box, cylinder, cone, sphere, mesh file) as Blender mesh data, in millimetres."""

import bmesh
import bpy
from mathutils import Matrix

from .. import _native

# Enough segments that a round silhouette deviates from the true circle by under 0.1 % of its radius.
ROUND_SEGMENTS = 96


def _matrix(m):
    return Matrix([list(row) for row in m])


def read_mesh_file(path):
    """The triangles of a mesh file as the collision world reads them (collision/mesh_loader.cpp):
    one reader for what is drawn and what collides, so the two cannot disagree."""
    vertices, triangles = _native.load_mesh(path)
    bm = bmesh.new()
    verts = [bm.verts.new(tuple(v)) for v in vertices]
    for a, b, c in triangles:
        if len({a, b, c}) < 3:
            continue  # a degenerate triangle has no area to draw
        try:
            bm.faces.new((verts[a], verts[b], verts[c]))
        except ValueError:  # the same triangle twice: drawn once
            pass
    return bm


def _add_shape(bm, shape, material_index):
    placed = _matrix(shape.body_from_shape)
    kind = shape.type
    if kind == "mesh":
        part = read_mesh_file(shape.mesh_file)
        bmesh.ops.transform(part, matrix=placed @ Matrix.Scale(shape.mesh_scale, 4), verts=part.verts)
    else:
        part = bmesh.new()
        if kind == "box":
            bmesh.ops.create_cube(part, size=1.0)
            size = shape.size
            scale = Matrix.Diagonal((size[0], size[1], size[2], 1.0))
            bmesh.ops.transform(part, matrix=placed @ scale, verts=part.verts)
        elif kind in ("cylinder", "cone"):
            top = shape.radius if kind == "cylinder" else shape.radius_top
            bmesh.ops.create_cone(part, cap_ends=True, cap_tris=False, segments=ROUND_SEGMENTS,
                                  radius1=shape.radius, radius2=top, depth=shape.height)
            bmesh.ops.transform(part, matrix=placed, verts=part.verts)
        elif kind == "sphere":
            bmesh.ops.create_uvsphere(part, u_segments=ROUND_SEGMENTS, v_segments=ROUND_SEGMENTS // 2,
                                      radius=shape.radius)
            bmesh.ops.transform(part, matrix=placed, verts=part.verts)
        else:
            raise ValueError(f"unknown shape type '{kind}'")
    for face in part.faces:
        face.material_index = material_index
        face.smooth = kind in ("cylinder", "cone", "sphere")
    mesh = bpy.data.meshes.new("semtwin_part")
    part.to_mesh(mesh)
    part.free()
    bm.from_mesh(mesh)
    bpy.data.meshes.remove(mesh)


def body_mesh(name, shapes, material_slot_of):
    """One mesh for all shapes of a body. material_slot_of(material name) gives the slot index."""
    bm = bmesh.new()
    for shape in shapes:
        _add_shape(bm, shape, material_slot_of(shape.material))
    mesh = bpy.data.meshes.new(name)
    bm.to_mesh(mesh)
    bm.free()
    return mesh
