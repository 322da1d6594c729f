"""Entry point that scripts/semtwin hands to `blender --background --python`."""
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))

from semtwin import cli  # noqa: E402

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
code = cli.main(argv)
if code:
    sys.exit(code)
