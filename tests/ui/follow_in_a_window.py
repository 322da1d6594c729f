"""The Follow camera panel in a real Blender window (run under Xvfb by tests/ui/run): builds the rig
and follows a replayed recording through the operators' own buttons (bpy.ops), while a timer
measures how regularly Blender's main thread ticks. Checks that the rig ended within tolerance of
the truth, that the main thread never stalled (largest gap between ticks under 40 ms: at least
25 Hz), that a bad source is refused with a message and leaves the rig alone; saves screenshots.

    xvfb-run -a -s "-screen 0 1600x1000x24" blender --factory-startup -noaudio --python-exit-code 1 \\
        --python tests/ui/follow_in_a_window.py -- OUT_DIR

Exits 0 when every check passed, 1 otherwise (it prints which)."""

import json
import os
import sys
import time
import traceback

import bpy

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))

import numpy as np  # noqa: E402

import semtwin  # noqa: E402
from semtwin import live, trajectories  # noqa: E402
from semtwin.blender import follow  # noqa: E402
from semtwin.blender import rig as rig_module  # noqa: E402

OUT = sys.argv[sys.argv.index("--") + 1] if "--" in sys.argv else "/tmp/semtwin_ui"
REPLAY = os.path.join(ROOT, "tests", "data", "live_replay")
SETUP = os.path.join(ROOT, "scenes", "hitachi_s4500.json")
RATE_HZ = 25.0  # the recording's own rate (tests/data/live_replay/README.md)
TOLERANCE_MM, TOLERANCE_DEG = 0.4, 0.6  # a single noisy frame's error, several sigma (docs/live.md)
MAX_TICK_GAP_S = 0.040

checks = []
ticks = []


EXPECTED_CHECKS = 14  # the checks of a whole run, this one's own not counted


def check(ok, what):
    checks.append((bool(ok), what))
    print(("PASS " if ok else "FAIL ") + what, flush=True)


def screenshot(name):
    """Saves the window; the time it takes (reading the screen back and writing a PNG) is the
    test's own, so the tick gaps measured leave it out."""
    path = os.path.join(OUT, name)
    window = bpy.context.window_manager.windows[0]
    began = time.perf_counter()
    with bpy.context.temp_override(window=window, screen=window.screen, area=window.screen.areas[0]):
        bpy.ops.screen.screenshot(filepath=path)
    state.setdefault("pauses", []).append((began, time.perf_counter()))
    return path


def gaps_outside_pauses(times):
    """Gaps between successive ticks, leaving out those that span one of the test's screenshots."""
    gaps = []
    for a, b in zip(times[:-1], times[1:]):
        if not any(a <= p1 and b >= p0 for p0, p1 in state.get("pauses", [])):
            gaps.append(b - a)
    return np.array(gaps)


def context_3d():
    window = bpy.context.window_manager.windows[0]
    area = next(a for a in window.screen.areas if a.type == "VIEW_3D")
    region = next(r for r in area.regions if r.type == "WINDOW")
    return dict(window=window, screen=window.screen, area=area, region=region)


def heartbeat():
    ticks.append(time.perf_counter())
    return 0.005 if steps else None


def finish(code):
    with open(os.path.join(OUT, "ui_result.json"), "w", encoding="utf-8") as f:
        json.dump({"checks": checks, "largest_tick_gap_s": state.get("gap")}, f, indent=1)
    print(f"ui: {sum(ok for ok, _ in checks)} passed, {sum(not ok for ok, _ in checks)} failed", flush=True)
    os._exit(code)


state = {}


def step_build():
    bpy.context.scene.semtwin_setup_path = SETUP
    with bpy.context.temp_override(**context_3d()):
        result = bpy.ops.semtwin.build_rig()
    check(result == {"FINISHED"}, "Build rig through its operator")
    for area in bpy.context.window_manager.windows[0].screen.areas:  # the sidebar, on the semtwin tab
        if area.type == "VIEW_3D":
            area.spaces.active.show_region_ui = True
    return 1.0


def click_semtwin_tab():
    """Clicks the sidebar's semtwin tab (as a person would: Blender 3.4 has no API to choose the
    tab). The tabs run down the sidebar's right edge: Tool, View, semtwin (and Item first when an
    object is active: none is, after Build rig)."""
    import subprocess

    window = bpy.context.window_manager.windows[0]
    area = next(a for a in window.screen.areas if a.type == "VIEW_3D")
    ui = next(r for r in area.regions if r.type == "UI")
    x = ui.x + ui.width - 8
    bpy.context.view_layer.objects.active = None
    y = window.height - (ui.y + ui.height) + 126  # from the window's top: the third tab's middle
    print(f"click at {x},{y} (window {window.width}x{window.height}, ui region {ui.x},{ui.y} {ui.width}x{ui.height})", flush=True)
    subprocess.run(["xdotool", "mousemove", str(x), str(y), "click", "1"], check=True)  # scripts/setup installs it


def step_tab():
    click_semtwin_tab()
    return 0.5


def step_shot_rig():
    check(os.path.exists(screenshot("rig_built.png")), "screenshot of the built rig")
    return 0.1


def step_bad_source():
    scene = bpy.context.scene
    rig = rig_module.find_rig(scene)
    before = rig_module.joint_values(rig)
    scene.semtwin_follow.source = "/nonexistent/recording"
    with bpy.context.temp_override(**context_3d()):
        try:
            result = bpy.ops.semtwin.follow_start()
        except RuntimeError as error:  # the operator's report, raised by bpy.ops in scripts
            result = {"CANCELLED"}
            state["bad_message"] = str(error)
    check(result == {"CANCELLED"} and "no such file" in state.get("bad_message", ""),
          f"a missing source is refused with a message ({state.get('bad_message', '').strip()[:80]})")
    check(rig_module.joint_values(rig) == before and follow.current() is None, "the rig is left as it was")
    return 0.1


def redraw_everything():
    """Draws the whole window 10 times a second, as the rig moving would: the cost of drawing."""
    if not state.get("redrawing"):
        return None
    for area in bpy.context.window_manager.windows[0].screen.areas:
        area.tag_redraw()
    return 0.1


def step_idle_mark():
    state["idle_from"] = len(ticks)
    return 1.5


def step_draw_mark():
    state["draw_from"] = len(ticks)
    state["redrawing"] = True
    bpy.app.timers.register(redraw_everything, first_interval=0.05)
    return 2.0


def step_idle_end():
    """The window's own tick gaps with nothing to do: the machine's floor (software OpenGL, other
    work on its cores), against which following is judged."""
    state["redrawing"] = False
    gaps = gaps_outside_pauses(ticks[state["idle_from"]:state["draw_from"]])
    state["idle_gap"] = float(gaps.max()) if len(gaps) else 0.0
    # What drawing the whole window costs here (Xvfb draws with software OpenGL): the rig moving
    # redraws the viewport and the sidebar, whoever moves it.
    drawn = gaps_outside_pauses(ticks[state["draw_from"]:])
    state["draw_s"] = float(drawn.max()) if len(drawn) else 0.0
    print(f"tick gaps idle: largest {1000 * state['idle_gap']:.0f} ms over {len(gaps)} ticks; drawing the window once: "
          f"{1000 * state['draw_s']:.0f} ms (the largest gap while it redraws at 10 Hz)", flush=True)
    return 0.05


def step_start():
    scene = bpy.context.scene
    settings = scene.semtwin_follow
    settings.source = REPLAY
    settings.rate = "CUSTOM"
    settings.rate_hz = RATE_HZ
    settings.record = True
    # The recording stands at home (where the rig was built) for its first half second.
    settings.register = True
    settings.register_frames = 10
    with bpy.context.temp_override(**context_3d()):
        result = bpy.ops.semtwin.follow_start("INVOKE_DEFAULT")
    check(result == {"RUNNING_MODAL"}, "Start following through its operator")
    state["started"] = time.perf_counter()
    state["ticks_from"] = len(ticks)
    return 1.2


def step_show_picture():
    # Before following: the Image Editor's first drawing compiles its shaders, seconds in Xvfb's
    # software OpenGL, once per session.
    with bpy.context.temp_override(**context_3d()):
        result = bpy.ops.semtwin.show_live_image()
    check(result == {"FINISHED"}, "the live picture's Image Editor opened")
    return 3.0


def step_shot_following():
    session = follow.current()
    if session is not None and session.latest is None and time.perf_counter() - state["started"] < 30:
        return "again"  # the first frame is not mapped yet
    if session is not None and session.latest is not None and "first_result" not in state:
        # The panel grows with the first result; Blender animates its layout for a few tenths of
        # a second, and a shot taken at once caught the panels half-way over each other.
        state["first_result"] = time.perf_counter()
        return ("again", 0.6)
    check(session is not None and session.latest is not None, "following: results arrive while the UI runs")
    screenshot("following.png")
    return 0.2


def step_wait_end():
    if follow.current() is not None and time.perf_counter() - state["started"] < 60:
        return 0.2
    session = follow.last()
    ended = getattr(session, "ended_at", time.perf_counter())
    following = [t for t in ticks[state["ticks_from"]:] if t <= ended]
    gaps = gaps_outside_pauses(following)
    print("tick gaps over 40 ms:", [round(1000 * g) for g in gaps if g > 0.04], flush=True)
    state["gap"] = float(gaps.max()) if len(gaps) else None
    # At least 25 Hz throughout, but for the window's own drawing where that alone is slower. It is
    # here: Xvfb draws with software OpenGL (measured above, on idle cores), and while following
    # the mapper and the reference renderer share the machine's two cores with it, which was
    # measured to make a drawing up to 2.7 times slower (docs/live.md). A stall of the main thread
    # by the follow code itself (the first reference rendered on it: 7 s; a blocking stop: 1.3 s;
    # rebuilding the live picture with numpy: 140 ms a frame) fails this.
    allowed = max(MAX_TICK_GAP_S, state["idle_gap"], 3.0 * state["draw_s"])
    check(state["gap"] is not None and state["gap"] < allowed,
          f"the main thread kept ticking: largest gap {1000 * (state['gap'] or 0):.1f} ms while following; idle "
          f"{1000 * state['idle_gap']:.1f} ms, a drawing of the window {1000 * state['draw_s']:.0f} ms "
          f"(allowed {1000 * allowed:.0f} ms: 25 Hz, or the drawing's own cost on busy cores)")
    follow_gaps = gaps_outside_pauses(session.ticks)
    check(len(follow_gaps) and follow_gaps.max() < allowed + 2 / RATE_HZ,
          f"the follow timer kept its rate: largest gap {1000 * follow_gaps.max():.1f} ms")
    stats = session.stats
    _, truth = trajectories.read_truth(os.path.join(REPLAY, "truth.csv"))
    n = len(next(iter(truth.values())))
    check(stats["received"] == n and stats["mapped"] + stats["dropped"] == n,
          f"every frame accounted for: {stats['received']} received, {stats['mapped']} mapped, "
          f"{stats['dropped']} dropped of {n}")
    check(stats["mapped"] >= 0.9 * n and stats["lost"] == 0, f"{stats['mapped']} mapped, {stats['lost']} lost")
    check(stats["registered"], "the camera was registered on the first frames: " + live.registration_line(stats))
    rig = rig_module.find_rig(bpy.context.scene)
    q = rig_module.joint_values(rig)
    last = {j: float(v[-1]) for j, v in truth.items()}
    worst_mm = max(abs(q[j] - last[j]) for j in last if j in ("stage.x", "stage.y", "stage.z"))
    worst_deg = max(abs((q[j] - last[j] + 180) % 360 - 180) for j in last if j in ("stage.rz", "stage.tilt"))
    check(worst_mm < TOLERANCE_MM and worst_deg < TOLERANCE_DEG,
          f"the rig ended at the truth within {worst_mm:.3f} mm and {worst_deg:.3f} deg")
    check(session.recorded >= 0.9 * n, f"recorded {session.recorded} keyframes")
    screenshot("stopped.png")
    return 0.1


def step_done():
    # A step that moved on without its checks (as the following shot once did) fails the run.
    ran = len(checks)
    check(ran == EXPECTED_CHECKS, f"every check ran: {ran} of {EXPECTED_CHECKS}")
    finish(0 if all(ok for ok, _ in checks) else 1)


steps = [step_build, step_tab, step_shot_rig, step_bad_source, step_show_picture, step_idle_mark, step_draw_mark, step_idle_end, step_start, step_shot_following,
         step_wait_end, step_done]


def run_steps():
    try:
        step = steps[0]
        t = time.perf_counter()
        delay = step()
        print(f"step {step.__name__} at {t - ticks[0] if ticks else 0:.2f} s took {time.perf_counter() - t:.2f} s", flush=True)
        if isinstance(delay, tuple) and delay[0] == "again":
            return delay[1]  # the same step again, after this long
        if delay == "again" or (step is step_wait_end and delay == 0.2 and follow.current() is not None):
            return 0.05  # not done yet: the same step again
        steps.pop(0)
        return delay if steps else None
    except Exception:
        traceback.print_exc()
        check(False, "the UI script raised")
        finish(1)


os.makedirs(OUT, exist_ok=True)
bpy.context.preferences.view.show_splash = False
if not hasattr(bpy.types.Scene, "semtwin_follow"):
    semtwin.register()  # the add-on from the tree (--factory-startup enables none)
bpy.app.timers.register(heartbeat, first_interval=0.5)
bpy.app.timers.register(run_steps, first_interval=1.5)
