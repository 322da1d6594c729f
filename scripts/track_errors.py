#!/usr/bin/python3
"""Per-joint errors of a mapped track against the truth of a simulated sequence:

    scripts/track_errors.py TRACK_CSV TRUTH_CSV

TRACK_CSV is what `semtwin map` writes, TRUTH_CSV what `semtwin sequence` writes beside its frames.
Prints, per joint, the RMS and the largest error over the frames both files hold (lost frames
count as missing and are listed), and the mean reprojection error."""
import csv
import math
import sys

FULL_TURN = ("stage.rz",)  # compared on the circle


def read(path):
    with open(path, newline="", encoding="utf-8") as f:
        return {int(row["frame"]): row for row in csv.DictReader(f)}


def main(argv):
    if len(argv) != 3:
        sys.exit(__doc__)
    track, truth = read(argv[1]), read(argv[2])
    joints = [k for k in next(iter(truth.values())) if k != "frame"]
    common = sorted(set(track) & set(truth))
    lost = [f for f in common if track[f]["status"] == "lost"]
    used = [f for f in common if f not in lost]
    if not used:
        sys.exit("no mapped frame in common with the truth")
    print(f"{len(used)} frames mapped, {len(lost)} lost{': ' + str(lost) if lost else ''}, "
          f"{len(set(truth) - set(track))} without a track row")
    for joint in joints:
        errors = []
        for f in used:
            e = float(track[f][joint]) - float(truth[f][joint])
            if joint in FULL_TURN:
                e = (e + 180.0) % 360.0 - 180.0
            errors.append(e)
        rms = math.sqrt(sum(e * e for e in errors) / len(errors))
        unit = "deg" if joint.endswith(("rz", "tilt")) else "mm"
        print(f"{joint:12s} RMS {rms:8.4f} {unit}   max {max(abs(e) for e in errors):8.4f} {unit}")
    reprojection = [float(track[f]["reprojection_px"]) for f in used]
    print(f"mean reprojection {sum(reprojection) / len(reprojection):.3f} px")


if __name__ == "__main__":
    main(sys.argv)
