"""Plain-Python tests of the core: import semtwin from the source tree (the extension is built
into blender_addon/semtwin/ by CMake)."""
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))

# Test data (images and ground truth) is in the repository: tests/data (see its README.md).
DATA = os.path.join(ROOT, "tests", "data")
OPENCV_DATA = "/usr/share/doc/opencv-doc/examples/data"

# OpenCV reads EXR (the render passes) only when asked to, before its first EXR read.
os.environ.setdefault("OPENCV_IO_ENABLE_OPENEXR", "1")
