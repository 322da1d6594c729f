#!/usr/bin/python3
"""The native renderer's CPU time per reference render, two builds side by side in one run (each
in its own process, alternated, so that the machine's load falls on both alike):

    /usr/bin/python3 scripts/bench_render_ab.py OLD_ADDON_DIR NEW_ADDON_DIR [--rounds 2]

ADDON_DIR: a blender_addon folder holding a built semtwin/_native module (e.g. a worktree of an
older commit, built). Prints each build's CPU seconds per render (one thread, three
configurations twice) and the ratio new / old."""

import argparse
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ONE_BUILD = """
import sys, time
sys.path.insert(0, sys.argv[1])
from semtwin import _native
setup = _native.load_setup(sys.argv[2])
r = _native.IrRenderer(setup, threads=1)
r.render({})
t = time.process_time()
for q in [{}, {'stage.x': 13.1, 'stage.rz': 20, 'stage.tilt': 10}, {'stage.z': 17, 'stage.y': 11.2, 'stage.tilt': 30}] * 2:
    r.render(q)
print((time.process_time() - t) / 6)
"""


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("old")
    p.add_argument("new")
    p.add_argument("--rounds", type=int, default=2)
    args = p.parse_args()
    setup = os.path.join(ROOT, "scenes", "hitachi_s4500.json")
    times = {"old": [], "new": []}
    for _ in range(args.rounds):
        for name in ("old", "new"):
            out = subprocess.run([sys.executable, "-c", ONE_BUILD, getattr(args, name), setup],
                                 capture_output=True, text=True, check=True).stdout
            times[name].append(float(out.strip().splitlines()[-1]))
    old, new = min(times["old"]), min(times["new"])
    print(f"old {old:.3f} s, new {new:.3f} s CPU per render; new / old {new / old:.3f}")


if __name__ == "__main__":
    main()
