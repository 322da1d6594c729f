"""The Blender-only part of semtwin: rig building, rendering, operators and panels (needs bpy)."""


def register():
    from . import calibration_ui, operators, panels

    operators.register()
    panels.register()
    calibration_ui.register()  # after panels: its panel hangs under the main one


def unregister():
    from . import calibration_ui, operators, panels

    calibration_ui.unregister()
    panels.unregister()
    operators.unregister()
