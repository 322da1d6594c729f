"""Times Blender's mathutils.bvhtree on the queries semtwin's CollisionWorld answers every frame, for
comparison with native/src/collision/collision_benchmark (FullSceneQuery).

Run inside Blender (bpy and mathutils exist only there):
    blender --background --factory-startup --python-exit-code 1 --python scripts/bench_collision_bvhtree.py

What it does per frame, at the same working configuration as the C++ benchmark:
  1. pose: every body's shapes as triangles (truncated cones and cylinders with 64 sides, spheres
     16 x 32), moved to the chamber by semtwin's kinematics, one BVHTree per body (a BVHTree cannot
     be moved, so moving bodies are rebuilt);
  2. collision: BVHTree.overlap for every checked pair (surfaces only: a body wholly inside another is
     missed);
  3. distance: for pairs whose bounds are within 1 mm, the nearest surface point of the other body
     to each vertex, both ways (vertex-to-surface: an upper bound of the true distance, exact only when
     a vertex is the closest feature; FCL/GJK measure solid to solid).
It prints the times and the distances it finds next to CollisionWorld's.
"""
import math
import os
import sys
import time

from mathutils import Matrix, Vector
from mathutils.bvhtree import BVHTree

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))
import semtwin  # noqa: E402

SIDES = 64
WORKING = {"left.b": -0.5, "right.b": -1.0, "right.c": 4.0, "stage.x": 10.0, "stage.tilt": 10.0, "stage.z": 12.0}


def shape_triangles(shape):
    """Vertices (shape frame, mm) and triangles of one set-up shape."""
    if shape.type == "box":
        hx, hy, hz = (s / 2 for s in shape.size)
        v = [(x, y, z) for x in (-hx, hx) for y in (-hy, hy) for z in (-hz, hz)]
        quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
        return v, [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    if shape.type == "sphere":
        r, rings, segs = shape.radius, 16, 32
        v = [(0, 0, -r)]
        for i in range(1, rings):
            phi = math.pi * i / rings - math.pi / 2
            v += [(r * math.cos(phi) * math.cos(2 * math.pi * k / segs), r * math.cos(phi) * math.sin(2 * math.pi * k / segs),
                   r * math.sin(phi)) for k in range(segs)]
        v.append((0, 0, r))
        tris = [(0, 1 + (k + 1) % segs, 1 + k) for k in range(segs)]
        for i in range(rings - 2):
            a, b = 1 + i * segs, 1 + (i + 1) * segs
            for k in range(segs):
                k1 = (k + 1) % segs
                tris += [(a + k, a + k1, b + k1), (a + k, b + k1, b + k)]
        top, last = len(v) - 1, 1 + (rings - 2) * segs
        tris += [(last + k, last + (k + 1) % segs, top) for k in range(segs)]
        return v, tris
    if shape.type in ("cylinder", "cone"):
        r0 = shape.radius
        r1 = shape.radius if shape.type == "cylinder" else shape.radius_top
        h = shape.height / 2
        ring = [(math.cos(2 * math.pi * k / SIDES), math.sin(2 * math.pi * k / SIDES)) for k in range(SIDES)]
        v = [(r0 * c, r0 * s, -h) for c, s in ring] + [(r1 * c, r1 * s, h) for c, s in ring]
        tris = []
        for k in range(SIDES):
            k1 = (k + 1) % SIDES
            tris += [(k, k1, SIDES + k1), (k, SIDES + k1, SIDES + k)]
        for k in range(1, SIDES - 1):
            tris += [(0, k + 1, k), (SIDES, SIDES + k, SIDES + k + 1)]
        return v, tris
    raise ValueError("mesh files are not read by this script: " + shape.mesh_file)


def matrix(m):
    return Matrix([list(row) for row in m])


def main():
    setup = semtwin.load_setup(os.path.join(ROOT, "scenes", "hitachi_s4500.json"))
    kin = semtwin.KinematicTree(setup)
    world = semtwin.CollisionWorld(setup)
    local = {}
    for body in setup.bodies:
        verts, tris = [], []
        for shape in body.shapes:
            v, t = shape_triangles(shape)
            m = matrix(shape.body_from_shape)
            base = len(verts)
            verts += [m @ Vector(p) for p in v]
            tris += [(a + base, b + base, c + base) for a, b, c in t]
        if verts:
            local[body.name] = (verts, tris)
    checked = world.checked_pairs

    def frame():
        poses = kin.forward(WORKING)
        posed, trees, bounds = {}, {}, {}
        for name, (verts, tris) in local.items():
            m = matrix(poses[name])
            pts = [m @ p for p in verts]
            posed[name] = pts
            trees[name] = BVHTree.FromPolygons(pts, tris)
            bounds[name] = (Vector([min(p[i] for p in pts) for i in range(3)]), Vector([max(p[i] for p in pts) for i in range(3)]))
        t_pose = time.perf_counter()
        hits = [(a, b) for a, b in checked if trees[a].overlap(trees[b])]
        t_hit = time.perf_counter()
        near = {}
        for a, b in checked:
            lo_a, hi_a = bounds[a]
            lo_b, hi_b = bounds[b]
            gap = Vector([max(0.0, lo_b[i] - hi_a[i], lo_a[i] - hi_b[i]) for i in range(3)]).length
            if gap > 1.0:
                continue
            best = math.inf
            for src, dst in ((a, b), (b, a)):
                for p in posed[src]:
                    hit = trees[dst].find_nearest(p, 1.0)
                    if hit[0] is not None:
                        best = min(best, hit[3])
            if best < 1.0:
                near[(a, b)] = best
        return hits, near, t_pose, t_hit

    frame()  # warm up
    runs = 20
    total = pose = hit = 0.0
    for _ in range(runs):
        t0 = time.perf_counter()
        hits, near, t_pose, t_hit = frame()
        t1 = time.perf_counter()
        total += t1 - t0
        pose += t_pose - t0
        hit += t_hit - t_pose
    print("mathutils.bvhtree, reference scene, %d triangles, %d checked pairs" %
          (sum(len(t) for _, t in local.values()), len(checked)))
    print("  pose + rebuild trees: %.2f ms" % (1e3 * pose / runs))
    print("  overlap, all pairs:   %.2f ms" % (1e3 * hit / runs))
    print("  vertex distances:     %.2f ms" % (1e3 * (total - pose - hit) / runs))
    print("  per frame:            %.2f ms" % (1e3 * total / runs))
    print("  colliding:", sorted(hits), "(CollisionWorld:", sorted((d.body_a, d.body_b) for d in world.colliding_pairs(WORKING)), ")")
    for (a, b), d in sorted(near.items()):
        print("  %s - %s: bvhtree %.4f mm, CollisionWorld %.4f mm" % (a, b, d, world.distance(a, b, WORKING).distance_mm))
    t0 = time.perf_counter()
    for _ in range(runs):
        world.colliding_pairs(WORKING)
        world.warnings(WORKING)
        world.clearances(WORKING)
    print("CollisionWorld from Python (collisions + warnings + clearances): %.3f ms" % (1e3 * (time.perf_counter() - t0) / runs))


main()
