"""The Blender-only part of semtwin: rig building, rendering, operators and panels (needs bpy)."""


def register():
    from . import calibration_ui, control_ui, operators, panels

    operators.register()
    panels.register()
    calibration_ui.register()  # after panels: its panel hangs under the main one
    control_ui.register()


def unregister():
    from . import calibration_ui, control_ui, operators, panels

    control_ui.unregister()
    calibration_ui.unregister()
    panels.unregister()
    operators.unregister()
