"""The one place where semtwin's conventions meet Blender's (no bpy needed, so plain Python can test it).

Camera frames: vision code uses OpenCV's (x right, y down, z forward); a Blender camera looks
along its -Z with +Y up. The two differ by a rotation of 180 degrees about x.

Pixels: OpenCV puts pixel centres at integer coordinates, origin at the top-left pixel's centre.
Blender's optical axis passes through the middle of the image, which in OpenCV coordinates is
((W - 1) / 2, (H - 1) / 2); Blender's own pixel coordinates start at the bottom left with
centres at half-integers.
"""

import numpy as np

# blender_camera_from_opencv_camera == opencv_camera_from_blender_camera: diag(1, -1, -1).
OPENCV_FROM_BLENDER_CAMERA = np.diag([1.0, -1.0, -1.0, 1.0])


def blender_local_from_opencv(parent_from_opencv_camera):
    """A 4x4 pose of an OpenCV-convention frame turned into the matrix a Blender camera or light
    object needs (its -Z along the frame's +z)."""
    return np.asarray(parent_from_opencv_camera, dtype=float) @ OPENCV_FROM_BLENDER_CAMERA


def opencv_from_blender_local(parent_from_blender_camera):
    return np.asarray(parent_from_blender_camera, dtype=float) @ OPENCV_FROM_BLENDER_CAMERA


def blender_camera_settings(width, height, focal_length_mm, pixel_pitch_mm, principal_point_px):
    """Blender camera and render settings that reproduce a pinhole camera exactly.

    Returns a dict: lens (mm), sensor_width (mm), sensor_fit, shift_x, shift_y, pixel_aspect_x,
    pixel_aspect_y. Blender measures the sensor along the fitted (here horizontal) axis and its
    shifts in units of the larger image dimension; a positive shift moves the view right / up,
    so the principal point moves left / down in OpenCV pixels.
    """
    pitch_x, pitch_y = float(pixel_pitch_mm[0]), float(pixel_pitch_mm[1])
    cx, cy = float(principal_point_px[0]), float(principal_point_px[1])
    larger = float(max(width, height))
    # Blender draws non-square pixels by stretching y: pixel_aspect_y / pixel_aspect_x = pitch_y / pitch_x.
    return {
        "lens": float(focal_length_mm),
        "sensor_fit": "HORIZONTAL",
        "sensor_width": width * pitch_x,
        "shift_x": ((width - 1) / 2.0 - cx) / larger,
        "shift_y": (cy - (height - 1) / 2.0) / larger * (pitch_y / pitch_x),
        "pixel_aspect_x": 1.0,
        "pixel_aspect_y": pitch_y / pitch_x,
    }


def intrinsics_from_blender_camera(width, height, lens, sensor_width, shift_x, shift_y, pixel_aspect_x=1.0,
                                   pixel_aspect_y=1.0):
    """K (OpenCV pixels) of a Blender camera with sensor_fit HORIZONTAL: the inverse of
    blender_camera_settings."""
    aspect = pixel_aspect_y / pixel_aspect_x
    larger = float(max(width, height))
    fx = lens / sensor_width * width
    fy = fx / aspect
    cx = (width - 1) / 2.0 - shift_x * larger
    cy = (height - 1) / 2.0 + shift_y * larger / aspect
    return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])


def opencv_from_blender_pixels(xy_blender, height):
    """Blender pixel coordinates (origin bottom-left corner, centres at half-integers) to OpenCV's
    (origin at the top-left pixel's centre)."""
    xy = np.asarray(xy_blender, dtype=float)
    return np.stack([xy[..., 0] - 0.5, height - xy[..., 1] - 0.5], axis=-1)


def blender_from_opencv_pixels(xy_opencv, height):
    xy = np.asarray(xy_opencv, dtype=float)
    return np.stack([xy[..., 0] + 0.5, height - xy[..., 1] - 0.5], axis=-1)


def project(K, camera_from_world, points_world):
    """Pinhole projection of N x 3 world points (mm) to N x 2 OpenCV pixels."""
    p = np.asarray(points_world, dtype=float)
    T = np.asarray(camera_from_world, dtype=float)
    pc = p @ T[:3, :3].T + T[:3, 3]
    if np.any(pc[:, 2] <= 0):
        raise ValueError("project: a point lies behind the camera")
    uv = pc @ np.asarray(K, dtype=float).T
    return uv[:, :2] / uv[:, 2:3]


def opencv_image_from_blender_pixels(pixels, width, height, channels=4):
    """A Blender image's flat pixel buffer (rows from the bottom) as an H x W x channels array
    with OpenCV's row order (rows from the top)."""
    image = np.asarray(pixels, dtype=np.float32).reshape(height, width, channels)
    return image[::-1].copy()


# Grey from colour: the weights Blender's colour management (its default OCIO configuration,
# Rec. 709 primaries) uses when it writes a "BW" PNG. A linear EXR keeps R, G and B, and the
# chamber's materials and highlights are not quite grey: reducing an EXR with other weights (or
# taking one channel) gives a different picture from the twin's PNG of the same render.
LUMA_REC709 = (0.2126, 0.7152, 0.0722)


def grey_from_colour(image, order="RGB"):
    """An H x W float32 grey image from H x W x C pixels in channel order `order` ("RGB" for
    Blender's pixel buffers, "BGR" for OpenCV's reads; a fourth channel, alpha, is ignored);
    a 2-D or one-channel image is returned as float32."""
    image = np.asarray(image)
    if image.ndim == 2:
        return np.ascontiguousarray(image, dtype=np.float32)
    if image.ndim != 3:
        raise ValueError(f"expected an H x W or H x W x C image, got shape {image.shape}")
    if image.shape[2] == 1:
        return np.ascontiguousarray(image[..., 0], dtype=np.float32)
    if image.shape[2] < 3:
        raise ValueError(f"expected 1, 3 or 4 channels, got {image.shape[2]}")
    if order not in ("RGB", "BGR"):
        raise ValueError(f"order must be 'RGB' or 'BGR', got {order!r}")
    r, g, b = LUMA_REC709
    weights = np.array([r, g, b] if order == "RGB" else [b, g, r], dtype=np.float32)
    return np.ascontiguousarray(image[..., :3].astype(np.float32) @ weights)


def linear_from_srgb(image):
    """Linear radiance (float32) from sRGB-encoded values in [0, 1], e.g. the native renderer's
    image: the IEC 61966-2-1 curve."""
    image = np.asarray(image)
    return np.where(image <= 0.04045, image / 12.92, ((image + 0.055) / 1.055) ** 2.4).astype(np.float32)
