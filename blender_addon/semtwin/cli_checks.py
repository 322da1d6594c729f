"""The command line's arguments checked before any work: counts in range, and outputs that can be
written. A refused command has rendered nothing and written nothing (docs/reliability.md)."""

import os

# Options that count something and the least each may be.
MINIMUM = {"count": 1, "samples": 1, "repeats": 1, "average": 1, "render_loop": 0, "settled_takes": 0}
# Outputs: files, then folders.
FILES = ("out", "save_blend")
FOLDERS = ("out_dir", "debug_dir")


def _existing_ancestor(path):
    folder = os.path.dirname(path)
    while folder and not os.path.exists(folder):
        parent = os.path.dirname(folder)
        if parent == folder:
            break
        folder = parent
    return folder or "."


def check_output(path, option, folder=False):
    """ValueError naming --option and the path when it could not be written (as a file, or a folder)."""
    flag = "--" + option.replace("_", "-")
    path = os.path.abspath(path)
    if os.path.exists(path):
        if folder and not os.path.isdir(path):
            raise ValueError(f"{flag} {path}: is a file, not a folder")
        if not folder and os.path.isdir(path):
            raise ValueError(f"{flag} {path}: is a folder; give a file name")
        if not os.access(path if folder else os.path.dirname(path), os.W_OK):
            raise ValueError(f"{flag} {path}: not writable")
        return
    ancestor = _existing_ancestor(path)
    if not os.path.isdir(ancestor):
        raise ValueError(f"{flag} {path}: cannot be made, {ancestor} is a file")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise ValueError(f"{flag} {path}: cannot be made, {ancestor} is not writable")


def check_arguments(args):
    if getattr(args, "frames_count", None) is not None:
        raise ValueError(f"--frames {args.frames_count}: --frames is where `map` reads frames from; "
                         "`sequence` takes the number of frames as --count N")
    for option, least in MINIMUM.items():
        value = getattr(args, option, None)
        if isinstance(value, int) and value < least:
            raise ValueError(f"--{option.replace('_', '-')} must be {least} or more, got {value}")
    for option in FILES + FOLDERS:
        value = getattr(args, option, None)
        if value:
            check_output(value, option, folder=option in FOLDERS)
