"""A set-up's mesh file is drawn with exactly the triangles the collision world reads from it:
Blender's rig and the collision checks share one reader (collision/mesh_loader.cpp)."""
import json

import bpy
import numpy as np

from semtwin import _native
from semtwin.blender import meshes

# A square pyramid whose base is one quad: a reader that kept the quad would draw 5 faces, the
# collision world's reader splits it into a fan (6 triangles).
PYRAMID_OBJ = """v 0 0 0
v 4 0 0
v 4 4 0
v 0 4 0
v 2 2 3
f 1 4 3 2
f 1 2 5
f 2 3 5
f 3 4 5
f 4 1 5
"""


def _setup_with_mesh(folder, scale):
    (folder / "pyramid.obj").write_text(PYRAMID_OBJ)
    setup = {
        "name": "mesh test",
        "bodies": [{"name": "chamber"}, {"name": "marker"},
                   {"name": "part", "shapes": [{"type": "mesh", "file": "pyramid.obj", "scale": scale,
                                                "origin": {"xyz": [10, 0, 5], "rpy": [0, 0, 90]}}]}],
        "joints": [{"name": "chamber.marker", "type": "fixed", "parent": "chamber", "child": "marker",
                    "origin": {"xyz": [1000, 0, 0]}},
                   {"name": "chamber.part", "type": "fixed", "parent": "chamber", "child": "part"}],
        "camera": {"resolution": [640, 480], "focal_length_mm": 8, "pixel_pitch_mm": 0.01, "frame_rate_hz": 50},
        "marker": {"body": "marker", "plate": [10, 10, 1.96], "cubes": {"rows": 1, "cols": 1, "size": 0.5}},
    }
    return _native.parse_setup(json.dumps(setup), str(folder), "mesh_test.json")


def test_a_mesh_shape_is_drawn_with_the_collision_worlds_triangles(tmp_path):
    setup = _setup_with_mesh(tmp_path, 2.0)
    shape = next(b for b in setup.bodies if b.name == "part").shapes[0]
    vertices, triangles = _native.load_mesh(shape.mesh_file)
    assert len(triangles) == 6
    mesh = meshes.body_mesh("part", [shape], lambda material: 0)
    try:
        assert [len(p.vertices) for p in mesh.polygons] == [3] * len(triangles)
        drawn = np.array([v.co for v in mesh.vertices])
        placed = np.asarray(shape.body_from_shape) @ np.vstack([2.0 * vertices.T, np.ones(len(vertices))])
        expected = placed[:3].T
        assert drawn.shape == expected.shape
        # Every vertex where the collision world has it (float32 in Blender), in the same order.
        np.testing.assert_allclose(drawn, expected, atol=1e-5)
    finally:
        bpy.data.meshes.remove(mesh)
