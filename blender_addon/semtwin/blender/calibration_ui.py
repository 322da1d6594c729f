"""The guided calibration panel: choose the images (a glob), run the calibration, see each image's
detection and the residuals, accept to write the result into a set-up file. Operators stay thin
over semtwin.calibration; the last run's record is kept in the scene (as JSON) until accepted."""

import json
import os

import bpy
from bpy.props import EnumProperty, FloatProperty, IntProperty, PointerProperty, StringProperty

from .. import calibration
from .panels import SubPanel

DETECTION_IMAGE = "semtwin calibration view"


class SemtwinCalibrationSettings(bpy.types.PropertyGroup):
    kind: EnumProperty(name="Measure", items=[
        ("intrinsics", "Intrinsics", "K and distortion from chessboard images"),
        ("extrinsics", "Camera pose", "the camera's pose from the board at known stage configurations"),
        ("response", "Tone response", "gamma from frames at known exposures"),
    ], default="intrinsics")
    images: StringProperty(name="Images", description="chessboard images or frames: a glob, e.g. //calib/*.png")
    board: StringProperty(name="Board", default="9x6", description="inner corners, COLUMNSxROWS")
    square_mm: FloatProperty(name="Square", default=25.0, min=0.001, unit="NONE", description="square size, mm")
    joints: StringProperty(name="Stage joints", subtype="FILE_PATH",
                           description="CSV of stage joint values, one row per image (camera pose)")
    stage_body: StringProperty(name="Board on", default="marker", description="the body the board is fixed to")
    exposures: StringProperty(name="Exposures", description="relative exposures, one per frame, comma-separated")
    record_path: StringProperty(name="Record", subtype="FILE_PATH", default="//camera_calibration.json")
    output_setup: StringProperty(name="Write set-up", subtype="FILE_PATH",
                                 description="the set-up file to write with the calibration (empty: next to the "
                                             "current one, with _calibrated in its name)")
    result: StringProperty(name="Last result", default="")  # the record, JSON
    view: IntProperty(name="View", default=0, min=0)


def _settings(context):
    return context.scene.semtwin_calibration


def _record(context):
    text = _settings(context).result
    return json.loads(text) if text else None


def _last_record(operator, context):
    """The last run's record; None, reported as the operator's error, before the first run."""
    record = _record(context)
    if record is None:
        operator.report({"ERROR"}, "run the calibration first")
    return record


def run_calibration(settings, setup_path):
    """The record of one calibration from the panel's settings (plain function, tested headless)."""
    images = calibration.expand_images(bpy.path.abspath(settings.images))
    if settings.kind == "response":
        exposures = [float(v) for v in settings.exposures.split(",") if v.strip()]
        if len(exposures) != len(images):
            raise ValueError(f"{len(images)} frames but {len(exposures)} exposures: one exposure per frame")
        return calibration.response(images, exposures)
    board = calibration.parse_board(settings.board)
    if settings.kind == "intrinsics":
        return calibration.intrinsics(images, board, settings.square_mm)
    from .. import _native

    setup = _native.load_setup(setup_path)
    if not settings.joints:
        raise ValueError("choose the CSV of stage joint values (one row per image) for the camera's pose")
    kin = _native.KinematicTree(setup)
    rows = [kin.validate(r) for r in calibration.read_joint_table(bpy.path.abspath(settings.joints))]
    if len(rows) != len(images):
        raise ValueError(f"{len(images)} images but {len(rows)} rows of stage joints")
    poses = calibration.stage_poses(setup, rows, settings.stage_body)
    return calibration.extrinsics(images, poses, setup.camera.K, list(setup.camera.distortion), board,
                                  settings.square_mm, base="chamber", hand=settings.stage_body)


class SEMTWIN_OT_calibrate(bpy.types.Operator):
    """Run the calibration on the chosen images and show its result (nothing is written yet)"""

    bl_idname = "semtwin.calibrate"
    bl_label = "Calibrate"

    def execute(self, context):
        settings = _settings(context)
        try:
            record = run_calibration(settings, bpy.path.abspath(context.scene.semtwin_setup_path))
        except (ValueError, OSError, RuntimeError) as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        settings.result = json.dumps(record)
        settings.view = 0
        self.report({"INFO"}, summary_lines(record)[0])
        return {"FINISHED"}


def summary_lines(record):
    if record["kind"] == "response":
        return [f"gamma {record['gamma']:.4f} +- {record['sigma']['gamma']:.4f}",
                f"residual {record['rms_255']:.2f} code values"]
    lines = [f"RMS reprojection {record['rms_px']:.3f} px over {len(record['views_used'])} views"]
    if record["kind"] == "intrinsics":
        K, s = record["K"], record["sigma"]
        lines += [f"fx {K[0][0]:.2f}+-{s['fx']:.2f}  fy {K[1][1]:.2f}+-{s['fy']:.2f}",
                  f"cx {K[0][2]:.2f}+-{s['cx']:.2f}  cy {K[1][2]:.2f}+-{s['cy']:.2f}",
                  "k1..k3 " + " ".join(f"{v:.4f}" for v in record["distortion"])]
    else:
        key = next(k for k in record if k.endswith("_from_camera"))
        t, st = record[key], record["sigma_camera"]["translation_mm"]
        lines += [f"camera at ({t[0][3]:.2f}, {t[1][3]:.2f}, {t[2][3]:.2f}) mm "
                  f"+- ({st[0]:.3f}, {st[1]:.3f}, {st[2]:.3f})"]
    if record.get("views_without_board"):
        lines.append(f"no board in {len(record['views_without_board'])} image(s)")
    return lines


def detection_image(record, index):
    """View `index` of the last run with its detected corners drawn (BGR array) and its caption."""
    import cv2
    import numpy as np

    detections = record.get("detections") or [{"source": s, "found": True, "corners_px": []}
                                              for s in record["views_used"]]
    d = detections[index % len(detections)]
    image = cv2.imread(d["source"], cv2.IMREAD_COLOR)
    if image is None:
        raise OSError(f"could not read {d['source']}")
    corners = np.asarray(d["corners_px"], np.float32).reshape(-1, 1, 2)
    board = tuple(record["board"]["inner_corners"]) if "board" in record else (0, 0)
    if d["found"] and len(corners):
        cv2.drawChessboardCorners(image, board, corners, True)
    caption = os.path.basename(d["source"])
    if d["source"] in record.get("views_used", []) and "view_rms_px" in record:
        caption += f": {record['view_rms_px'][record['views_used'].index(d['source'])]:.3f} px RMS"
    elif not d["found"]:
        caption += ": board not found"
    return image, caption


class SEMTWIN_OT_calibration_view(bpy.types.Operator):
    """Show one image of the last run with its detection (in the image editor's 'semtwin calibration view')"""

    bl_idname = "semtwin.calibration_view"
    bl_label = "Show detection"

    step: IntProperty(default=0)

    def execute(self, context):
        import numpy as np

        settings, record = _settings(context), _last_record(self, context)
        if record is None:
            return {"CANCELLED"}
        count = len(record.get("detections") or record["views_used"])
        settings.view = (settings.view + self.step) % count
        try:
            bgr, caption = detection_image(record, settings.view)
        except OSError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        h, w = bgr.shape[:2]
        image = bpy.data.images.get(DETECTION_IMAGE)
        if image is None or tuple(image.size) != (w, h):
            if image is not None:
                bpy.data.images.remove(image)
            image = bpy.data.images.new(DETECTION_IMAGE, w, h)
        rgba = np.ones((h, w, 4), np.float32)
        rgba[..., :3] = bgr[::-1, :, ::-1] / 255.0  # Blender's rows start at the bottom, RGB
        image.pixels.foreach_set(rgba.ravel())
        image.update()
        self.report({"INFO"}, caption)
        return {"FINISHED"}


class SEMTWIN_OT_calibration_accept(bpy.types.Operator):
    """Write the last result: its record, and a set-up file carrying it (the current one untouched)"""

    bl_idname = "semtwin.calibration_accept"
    bl_label = "Accept"

    def execute(self, context):
        settings, record = _settings(context), _last_record(self, context)
        if record is None:
            return {"CANCELLED"}
        setup_path = bpy.path.abspath(context.scene.semtwin_setup_path)
        if not setup_path:
            self.report({"ERROR"}, "choose the set-up file the calibration is for")
            return {"CANCELLED"}
        out = bpy.path.abspath(settings.output_setup) or os.path.splitext(setup_path)[0] + "_calibrated.json"
        try:
            calibration.write_json(bpy.path.abspath(settings.record_path), record)
            calibration.apply_to_setup(setup_path, record, out)
        except (ValueError, OSError, RuntimeError) as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        context.scene.semtwin_setup_path = out
        self.report({"INFO"}, f"calibration written into {out}")
        return {"FINISHED"}


class SEMTWIN_PT_calibration(SubPanel, bpy.types.Panel):
    bl_idname = "SEMTWIN_PT_calibration"
    bl_label = "Calibrate camera"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        s = _settings(context)
        layout.prop(s, "kind")
        layout.prop(s, "images")
        if s.kind == "response":
            layout.prop(s, "exposures")
        else:
            row = layout.row()
            row.prop(s, "board")
            row.prop(s, "square_mm")
        if s.kind == "extrinsics":
            layout.prop(s, "joints")
            layout.prop(s, "stage_body")
        layout.operator("semtwin.calibrate", icon="PLAY")
        record = _record(context)
        if record is None:
            return
        box = layout.box()
        for line in summary_lines(record):
            box.label(text=line)
        if record["kind"] != "response":
            row = box.row(align=True)
            row.operator("semtwin.calibration_view", text="", icon="TRIA_LEFT").step = -1
            row.operator("semtwin.calibration_view", text=f"View {s.view + 1}").step = 0
            row.operator("semtwin.calibration_view", text="", icon="TRIA_RIGHT").step = 1
        layout.prop(s, "record_path")
        layout.prop(s, "output_setup")
        layout.operator("semtwin.calibration_accept", icon="CHECKMARK")


CLASSES = (SemtwinCalibrationSettings, SEMTWIN_OT_calibrate, SEMTWIN_OT_calibration_view,
           SEMTWIN_OT_calibration_accept, SEMTWIN_PT_calibration)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.semtwin_calibration = PointerProperty(type=SemtwinCalibrationSettings)


def unregister():
    del bpy.types.Scene.semtwin_calibration
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
