"""Pictures that show what the mapping did, like the paper's Figs. 8-11: every correspondence
coloured by the filter that dropped it, the final reprojection of the marker over the frame, and
the reference map with its marker coordinates."""

import os

import cv2
import numpy as np

from . import _native
from .conventions import project

# BGR per stage that dropped a correspondence (result["dropped_at"] holds _native.Dropped values).
_D = _native.Dropped
STAGE_COLOURS = {int(_D.kept): (0, 220, 0), int(_D.static_point): (160, 160, 160),
                 int(_D.outside_marker): (0, 140, 255), int(_D.off_plane): (0, 0, 255),
                 int(_D.reprojection): (255, 0, 255)}
STAGE_NAMES = {int(d): d.description for d in _D.__members__.values()}


def _colour(image):
    img = image
    if img.dtype == np.uint16:
        img = (img / 257).astype(np.uint8)
    elif img.dtype == np.float32:
        img = np.clip(img * 255, 0, 255).astype(np.uint8)
    return cv2.cvtColor(img, cv2.COLOR_GRAY2BGR) if img.ndim == 2 else img.copy()


def _upscale(img, factor=2):
    return cv2.resize(img, None, fx=factor, fy=factor, interpolation=cv2.INTER_NEAREST)


def _legend(img, lines):
    for i, (text, colour) in enumerate(lines):
        cv2.putText(img, text, (8, 18 + 16 * i), cv2.FONT_HERSHEY_SIMPLEX, 0.45, colour, 1, cv2.LINE_AA)


def correspondences(frame, result, factor=2):
    img = _upscale(_colour(frame), factor)
    outline = np.asarray(result.get("predicted_outline", []))
    if len(outline):
        pts = ((outline + 0.5) * factor - 0.5).astype(np.int32)
        cv2.polylines(img, [pts], True, (255, 200, 0), 1, cv2.LINE_AA)
    counts = {}
    for (x, y), stage in zip(np.asarray(result.get("frame_px", [])).reshape(-1, 2), result.get("dropped_at", [])):
        counts[stage] = counts.get(stage, 0) + 1
        centre = (int(round((x + 0.5) * factor - 0.5)), int(round((y + 0.5) * factor - 0.5)))
        cv2.circle(img, centre, 4, STAGE_COLOURS[stage], 1, cv2.LINE_AA)
    _legend(img, [(f"{STAGE_NAMES[s]}: {counts.get(s, 0)}", STAGE_COLOURS[s]) for s in sorted(STAGE_NAMES)]
            + [(f"{result['status']} {result.get('message', '')}"[:80], (255, 255, 255))])
    return img


def reprojection(frame, result, setup, factor=2):
    """The marker's box edges and aligned corners, reprojected with the joints' configuration."""
    img = _upscale(_colour(frame), factor)
    if result["status"] == "lost":
        _legend(img, [(f"lost: {result.get('message', '')}"[:80], (0, 0, 255))])
        return img
    T = np.asarray(result["camera_from_marker_kinematic"])
    K = setup.camera.K
    body = next(b for b in setup.bodies if b.name == setup.marker.body)
    for shape in body.shapes:
        half = np.asarray(shape.size) / 2
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
        placed = corners @ np.asarray(shape.body_from_shape)[:3, :3].T + np.asarray(shape.body_from_shape)[:3, 3]
        px = (project(K, T, placed) + 0.5) * factor - 0.5
        for a in range(8):
            for b in range(a + 1, 8):
                if bin(a ^ b).count("1") == 1:
                    cv2.line(img, tuple(np.round(px[a]).astype(int)), tuple(np.round(px[b]).astype(int)),
                             (0, 220, 255), 1, cv2.LINE_AA)
    for p in np.asarray(result.get("corner_px", [])).reshape(-1, 2):
        cv2.drawMarker(img, tuple(np.round((p + 0.5) * factor - 0.5).astype(int)), (0, 255, 0), cv2.MARKER_CROSS, 6)
    _legend(img, [(f"{result['status']}: reprojection {result['reprojection_px']:.3f} px, "
                   f"{result['inliers']} inliers, {result.get('corners', 0)} corners", (255, 255, 255))])
    return img


def reference_map(render, ref_map, factor=3):
    img = _upscale(_colour(render), factor)
    for (x, y), (X, Y, Z) in zip(ref_map.xy, ref_map.marker_xyz):
        c = (int(round((x + 0.5) * factor - 0.5)), int(round((y + 0.5) * factor - 0.5)))
        cv2.circle(img, c, 4, (0, 220, 0), 1, cv2.LINE_AA)
        cv2.putText(img, f"{X:.1f},{Y:.1f},{Z:.1f}", (c[0] + 5, c[1] - 3), cv2.FONT_HERSHEY_SIMPLEX, 0.3,
                    (0, 255, 255), 1, cv2.LINE_AA)
    _legend(img, [(f"reference map: {ref_map.size} features on the marker of {ref_map.detected}", (255, 255, 255))])
    return img


def write_frame_images(directory, index, frame, result, setup):
    os.makedirs(directory, exist_ok=True)
    cv2.imwrite(os.path.join(directory, f"frame_{index:04d}_correspondences.png"), correspondences(frame, result))
    cv2.imwrite(os.path.join(directory, f"frame_{index:04d}_reprojection.png"), reprojection(frame, result, setup))


STATUS_COLOURS = {"tracked": (80, 220, 80), "low_confidence": (0, 200, 255), "lost": (60, 60, 255)}


def outline_overlay(frame, outline_px, status, lines=()):
    """The captured frame (grey) with the twin's marker drawn over it: every box's twelve edges
    from its eight corners (LiveEngine's outline_px, 8 per box, corner i at x = i & 1, y = i & 2,
    z = i & 4), coloured by the frame's status, and a few lines of text. BGR uint8."""
    grey = frame if frame.dtype == np.uint8 else np.clip(frame / (257.0 if frame.dtype == np.uint16 else 1 / 255.0), 0, 255).astype(np.uint8)
    img = cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR)
    colour = STATUS_COLOURS.get(status, (255, 255, 255))
    corners = np.asarray(outline_px, float).reshape(-1, 8, 2)
    for box in corners:
        for i in range(8):
            for bit in (1, 2, 4):
                j = i | bit
                if j == i or not np.all(np.isfinite(box[[i, j]])):
                    continue
                a, b = (tuple(int(round(v * 4)) for v in box[k]) for k in (i, j))
                cv2.line(img, a, b, colour, 1, cv2.LINE_AA, shift=2)
    _legend(img, [(text, colour) for text in lines])
    return img
