"""Captured frames in: image folders, single images, video files and live devices (OpenCV's
VideoCapture). A frame that cannot be read is reported, not raised, so a run goes on."""

import os

import cv2
import numpy as np

from .conventions import grey_from_colour

IMAGE_EXTENSIONS = (".png", ".tif", ".tiff", ".jpg", ".jpeg", ".bmp", ".pgm", ".ppm", ".exr")


class FrameError(ValueError):
    """A frame that could not be read: the message says which and why."""


def to_grey(image, name="frame"):
    """A 2-D uint8, uint16 or float32 array from whatever a reader gave (colour is reduced to grey)."""
    if image is None or not hasattr(image, "ndim") or image.size == 0:
        raise FrameError(f"{name}: empty or unreadable image")
    if image.ndim == 3 and image.shape[2] in (3, 4):
        # The weights the twin's own grey renders use (OpenCV reads B, G, R).
        grey = grey_from_colour(image, "BGR")
        if image.dtype in (np.uint8, np.uint16):
            grey = np.clip(np.rint(grey), 0, np.iinfo(image.dtype).max).astype(image.dtype)
        image = grey
    elif image.ndim == 3 and image.shape[2] == 1:
        image = image[..., 0]
    if image.ndim != 2:
        raise FrameError(f"{name}: expected a grey or colour image, got shape {image.shape}")
    if image.dtype not in (np.uint8, np.uint16, np.float32):
        if image.dtype == np.float64:
            image = image.astype(np.float32)
        else:
            raise FrameError(f"{name}: unsupported pixel type {image.dtype}")
    return np.ascontiguousarray(image)


def load_frame(path):
    """One image file as a grey array; FrameError if it cannot be read."""
    if not os.path.isfile(path):
        raise FrameError(f"{path}: no such file")
    image = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    if image is None:
        raise FrameError(f"{path}: not an image OpenCV can read (corrupt or truncated?)")
    return to_grey(image, path)


def frames(source):
    """Yields (index, name, image or FrameError) from a folder of images (sorted by name), one
    image, a video file, or a live device ("/dev/video0" or a number)."""
    if isinstance(source, int) or (isinstance(source, str) and source.isdigit()):
        yield from _capture(int(source), f"device {source}")
        return
    if os.path.isdir(source):
        names = sorted(n for n in os.listdir(source) if n.lower().endswith(IMAGE_EXTENSIONS))
        if not names:
            raise FrameError(f"{source}: the folder holds no images ({', '.join(IMAGE_EXTENSIONS)})")
        for i, name in enumerate(names):
            path = os.path.join(source, name)
            try:
                yield i, name, load_frame(path)
            except FrameError as error:
                yield i, name, error
        return
    if not os.path.exists(source):
        raise FrameError(f"{source}: no such file, folder or device")
    if source.lower().endswith(IMAGE_EXTENSIONS):
        try:
            yield 0, os.path.basename(source), load_frame(source)
        except FrameError as error:
            yield 0, os.path.basename(source), error
        return
    yield from _capture(source, os.path.basename(source))


def _capture(source, label):
    cap = cv2.VideoCapture(source)
    if not cap.isOpened():
        raise FrameError(f"{label}: OpenCV cannot open it as a video or device")
    try:
        i = 0
        while True:
            ok, image = cap.read()
            if not ok:
                break
            try:
                yield i, f"{label}#{i}", to_grey(image, f"{label}#{i}")
            except FrameError as error:
                yield i, f"{label}#{i}", error
            i += 1
    finally:
        cap.release()
