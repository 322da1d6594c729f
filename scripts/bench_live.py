#!/usr/bin/python3
"""The live replay benchmark: a captured trajectory turned by hand (all five stage joints, knob
speeds up to 0.5 mm/s and 2 deg/s, with stops), replayed at the camera's rate into the live
engine as a live camera would deliver it. Prints the share of frames mapped, the latency from a
frame's arrival to its mapped joints (p50, p99, max), drops, and the per-joint RMS error against
the truth while moving and at rest (a second or more after a stop).

    /usr/bin/python3 scripts/bench_live.py [--seconds 10] [--rate 50] [--seed 0] [--camera NAME]
                                           [--frames-dir DIR] [--out DIR]

--camera picks the camera model the frames pass through (see CAMERAS), --painter how they are
rendered (trajectories.PAINTERS): the frames are rendered once per (seed, camera, painter) into
--frames-dir and reused. Rendering 500 frames takes 5-10 minutes on 2
cores; the replay itself takes the trajectory's length."""

import argparse
import json
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))

import numpy as np  # noqa: E402

from semtwin import _native, live, trajectories  # noqa: E402

SETUP = os.path.join(ROOT, "scenes", "hitachi_s4500.json")
# Camera models the frames may pass through: the reference set-up's, and others a real analogue
# camera could be (the response, blur, vignetting and noise differ from what the set-up says).
CAMERAS = {
    "reference": {},
    "other": dict(blur_sigma_px=0.9, vignetting=0.1, black_level=0.03, shot_noise=0.006, read_noise=0.006,
                  line_jitter_px=0.1, gamma=0.5),
    "quiet": dict(blur_sigma_px=0.6, vignetting=0.05, black_level=0.01, shot_noise=0.001, read_noise=0.003,
                  line_jitter_px=0.05),
}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--rate", type=float, default=50.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--camera", choices=sorted(CAMERAS), default="reference")
    p.add_argument("--register", type=float, default=0.0, metavar="SECONDS",
                   help="the first SECONDS (the stage at rest at home) register the camera, as an operator would")
    p.add_argument("--painter", choices=sorted(trajectories.PAINTERS), default="coarse",
                   help="how the frames are rendered: coarse (the default, its sampling noise frozen into each "
                        "render, a bias that changes from stop to stop) or fine (about 3 times the cost)")
    p.add_argument("--frames-dir", default=None, help="where the frames are (made there if missing)")
    p.add_argument("--out", default=os.path.join(ROOT, "out", "bench_live"))
    args = p.parse_args()
    setup = _native.load_setup(SETUP)
    frames_dir = args.frames_dir or os.path.join(args.out, f"frames_{args.camera}_seed{args.seed}_{args.seconds:g}s"
                                                    + ("" if args.painter == "coarse" else f"_{args.painter}"))
    times, truth, moving = trajectories.hand_knob_trajectory(setup, args.seconds, args.rate, seed=args.seed)
    if not os.path.exists(os.path.join(frames_dir, "truth.csv")):
        started = time.perf_counter()
        trajectories.render_frames(setup, truth, frames_dir, seed=args.seed, camera=CAMERAS[args.camera],
                                   say=lambda t: print(t, flush=True), painter=args.painter)
        print(f"{len(truth)} frames rendered in {time.perf_counter() - started:.0f} s", flush=True)
    track_csv = os.path.join(args.out, f"track_{args.camera}_seed{args.seed}.csv")
    register_frames = int(round(args.register * args.rate))
    if register_frames and any(moving[:register_frames]):
        raise SystemExit(f"--register {args.register}: the stage moves within that time")
    results, stats = live.follow(SETUP, frames_dir, track_csv, rate=args.rate, progress=False, say=print,
                                 register_frames=register_frames)
    mapped = {r["frame"]: r for r in results if r["status"] != "lost"}
    since_motion = np.zeros(len(times))
    last = -1e9
    for i, (t, m) in enumerate(zip(times, moving)):
        last = t if m else last
        since_motion[i] = t - last
    report = {"frames": len(truth), "camera": args.camera, "seed": args.seed, "rate_hz": args.rate,
              "mapped_share": stats["mapped"] / len(truth), "dropped": stats["dropped"], "lost": stats["lost"],
              "latency_p50_ms": stats["latency_p50_ms"], "latency_p99_ms": stats["latency_p99_ms"],
              "latency_max_ms": stats["latency_max_ms"], "references": stats["references"], "joints": {}}
    sigma_ratio = {}
    for n in truth[0]:
        err = np.array([mapped[i]["joints"][n] - truth[i][n] if i in mapped else np.nan for i in range(len(truth))])
        if n == "stage.rz":
            err = (err + 180.0) % 360.0 - 180.0
        sig = np.array([mapped[i]["sigma"][n] if i in mapped else np.nan for i in range(len(truth))])
        # The frames that registered the camera were mapped before it: not the twin's accuracy.
        ok = np.isfinite(err) & (np.arange(len(err)) >= register_frames)
        move, rest = ok & np.array(moving), ok & (since_motion >= 1.0)
        rms = lambda e: float(np.sqrt(np.mean(e ** 2))) if len(e) else float("nan")  # noqa: E731
        report["joints"][n] = {"moving_rms": rms(err[move]), "rest_rms": rms(err[rest]),
                               "rest_bias": float(np.mean(err[rest])) if rest.any() else float("nan"),
                               "rest_sigma": float(np.median(sig[rest])) if rest.any() else float("nan")}
        sigma_ratio[n] = rms(err[rest]) / report["joints"][n]["rest_sigma"] if rest.any() else float("nan")
    print(json.dumps(report, indent=1))
    print(f"\n{report['mapped_share'] * 100:.1f} % of {len(truth)} frames mapped at {args.rate:g} Hz, "
          f"{stats['dropped']} dropped; latency p50 {stats['latency_p50_ms']:.1f} ms, p99 {stats['latency_p99_ms']:.1f} ms, "
          f"max {stats['latency_max_ms']:.1f} ms; {stats['references']} native references")
    print(f"{'joint':11s} {'moving RMS':>11s} {'at rest RMS':>12s} {'rest bias':>10s} {'rest 1 sigma':>13s}")
    for n, j in report["joints"].items():
        print(f"{n:11s} {j['moving_rms']:11.4f} {j['rest_rms']:12.4f} {j['rest_bias']:+10.4f} {j['rest_sigma']:13.4f}")
    with open(os.path.join(args.out, f"bench_live_{args.camera}_seed{args.seed}.json"), "w", encoding="utf-8") as f:
        json.dump(report, f, indent=1)


if __name__ == "__main__":
    main()
