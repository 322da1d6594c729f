"""Following a camera: the live engine (semtwin.LiveEngine: capture, mapping and the native
reference renderer on threads of their own) driven from Python without Blender. `semtwin follow`
and `semtwin map` run on it; the Blender add-on's Follow camera panel polls the same engine from
a timer (semtwin.blender.follow)."""

import os
import time

from . import _native, frame_mapping, safe_writes

# What `--rate` may say besides a number: the recording's own rate (a video's; else the set-up's
# camera rate), the set-up's camera rate, or as fast as the mapper takes the frames.
RATE_NAMES = {"source": -1.0, "fast": 0.0}


def replay_rate(rate, setup):
    """The engine's replay_rate_hz for a rate given as a number (Hz), "source", "camera" or "fast"."""
    if rate is None or rate == "camera":
        return float(setup.camera.frame_rate_hz)
    if isinstance(rate, str):
        if rate in RATE_NAMES:
            return RATE_NAMES[rate]
        try:
            rate = float(rate)
        except ValueError:
            raise ValueError(f"rate {rate!r}: give frames per second, 'source', 'camera' or 'fast'") from None
    if not rate >= 0 or rate == float("inf"):
        raise ValueError(f"rate {rate!r}: must be 0 (as fast as possible) or more frames per second")
    return float(rate)


def open_engine(setup, start=None, rate=None, lossless=False, smooth=True, response_exponent=True):
    """A LiveEngine for `setup` (a Setup or a path) whose frames begin near `start` ({joint: value}).
    response_exponent=False maps with the set-up's response curve instead of fitting the camera's."""
    if isinstance(setup, str):
        setup = _native.load_setup(setup)
    return _native.LiveEngine(setup, start or {}, replay_rate_hz=replay_rate(rate, setup), lossless=lossless,
                              filter=smooth, response_exponent=response_exponent)


def follow(setup_path, source, out_csv, rate=None, duration=None, start=None, smooth=True, lossless=False,
           register_frames=0, on_result=None, say=print, progress=True, keep_results=True, response_exponent=True):
    """Follows `source` (a device, /dev/videoN, a video, an image folder or a pipeline) and writes
    every mapped frame to out_csv. Stops at the source's end or after `duration` seconds. With
    register_frames > 0 the set-up stands at `start` (home for joints not named) for that many
    first frames, which register the camera (LiveEngine.register_at). Returns (results, stats).
    Bad sources raise ValueError before anything is written. keep_results=False for a whole shift:
    each result is some kB, so the list is left empty (the CSV has them all)."""
    if duration is not None and not duration > 0:
        raise ValueError(f"duration {duration!r}: must be a positive number of seconds")
    if not (isinstance(register_frames, int) and register_frames >= 0):
        raise ValueError(f"register_frames {register_frames!r}: must be 0 (no registration) or a number of frames")
    setup = _native.load_setup(setup_path)
    replay_rate(rate, setup)
    _native.frame_source_info(source)  # a bad source is refused before the first reference is rendered
    _native.KinematicTree(setup).check(start or {})  # and a bad start before the track is created
    writer = frame_mapping.TrackWriter(out_csv, _native.KinematicTree(setup).joints_moving("marker"))
    try:
        engine = open_engine(setup, start, rate, lossless, smooth, response_exponent)
    except Exception:
        writer.close()
        raise
    bar = frame_mapping.Progress() if progress else None
    results = []
    tally = frame_mapping.Tally()

    def hand_on(finished):
        for r in finished:
            with safe_writes.whole():  # its row and what on_result makes of it (keyframes), or neither
                writer.write(r["frame"], r)
                tally.add(r)
                if keep_results:
                    results.append(r)
                if on_result:
                    on_result(r)
            if bar:
                bar.update(tally.frames, r["status"])

    try:
        if register_frames:
            engine.register_at(start or {}, register_frames)
        engine.start(source)
        began = time.perf_counter()
        while True:
            done = not engine.running
            hand_on(engine.drain())
            if done or (duration is not None and time.perf_counter() - began >= duration):
                break
            time.sleep(0.01)
    finally:
        # However the loop ended (the source's end, an error, Ctrl-C): the frames already mapped
        # are written and handed on, and the track is published with them.
        engine.stop()
        try:
            hand_on(engine.drain())
        finally:
            writer.close()
        if bar:
            bar.close()
    stats = engine.stats()
    if stats["source_error"]:
        say(f"source: {stats['source_error']}")
    if register_frames:
        say(registration_line(stats))
    say(summary(tally, stats))
    say(f"track: {os.path.abspath(out_csv)}")
    return results, stats


def registration_line(stats):
    """What the camera registration did, for the terminal and the panel."""
    if not stats["registered"]:
        left = stats["registration_frames_left"]
        return f"camera not registered: {left} frame(s) at the known configuration still to map" if left else \
            "camera not registered"
    dx, dy, dz = (1000 * v for v in stats["registration_offset_mm"])
    sx, sy, sz = (1000 * v for v in stats["registration_spread_mm"])
    return (f"camera registered: the marker moved ({dx:+.1f}, {dy:+.1f}, {dz:+.1f}) um (camera x, y, z: z along "
            f"the line of sight), {stats['registration_rotation_deg']:.3f} deg; frames spread ({sx:.1f}, {sy:.1f}, "
            f"{sz:.1f}) um 1 sigma")


def summary(tally, stats):
    """The closing line: a frame_mapping.Tally of the results (or the results themselves) and the engine's stats."""
    line = tally.line() if isinstance(tally, frame_mapping.Tally) else frame_mapping.summary_line(tally)
    return (line + f"; {stats['received']} received, {stats['dropped']} dropped, "
            f"{stats['references']} references rendered natively, latency p50 {stats['latency_p50_ms']:.1f} ms, "
            f"p99 {stats['latency_p99_ms']:.1f} ms")
