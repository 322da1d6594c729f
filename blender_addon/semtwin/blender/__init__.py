"""The Blender-only part of semtwin: rig building, rendering, operators and panels (needs bpy)."""


def register():
    from . import control_ui, operators, panels

    operators.register()
    panels.register()
    control_ui.register()


def unregister():
    from . import control_ui, operators, panels

    control_ui.unregister()
    panels.unregister()
    operators.unregister()
