"""A family of analogue IR chamber cameras the set-up does not describe: each parameter of the
camera model (semtwin.simulate_ir_capture's arguments) drawn from a range a real camera could
have. The benchmarks judge mapping and control over cameras drawn from it, not over the
set-up's own."""

# (low, high) of each parameter, uniform.
CAMERA_RANGES = {
    "gamma": (0.35, 0.6), "knee": (0.7, 1.0), "knee_slope": (0.3, 0.7), "black_level": (0.0, 0.05),
    "gain": (0.75, 1.25), "vignetting": (0.0, 0.25), "blur_sigma_px": (0.4, 1.0), "blur_along_lines_px": (0.0, 0.6),
    "line_jitter_px": (0.0, 0.2), "interlace_offset_px": (-0.3, 0.3), "fixed_pattern_gain": (0.0, 0.02),
    "shot_noise": (0.002, 0.008), "read_noise": (0.003, 0.012),
}
# Half the cameras deliver uncompressed frames, the others JPEG at one of these qualities.
JPEG_QUALITIES = (0, 0, 75, 90)


def draw_camera(rng):
    """One camera ({name: value}) from a numpy Generator; its fixed pattern has its own seed."""
    c = {k: float(rng.uniform(lo, hi)) for k, (lo, hi) in CAMERA_RANGES.items()}
    c["jpeg_quality"] = int(rng.choice(JPEG_QUALITIES))
    c["pattern_seed"] = int(rng.integers(1, 1 << 30))
    return c


def describe(camera):
    """A short line naming the parameters that matter most to the mapping."""
    return (f"gamma {camera['gamma']:.2f}, knee {camera['knee']:.2f}, vignetting {camera['vignetting']:.2f}, "
            f"blur {camera['blur_sigma_px']:.2f}+{camera['blur_along_lines_px']:.2f} px, "
            f"jitter {camera['line_jitter_px']:.2f} px, jpeg {camera['jpeg_quality'] or 'no'}")
