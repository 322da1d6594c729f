"""The Blender-only part of semtwin: rig building, rendering, operators and panels (needs bpy)."""


def register():
    from . import operators, panels

    operators.register()
    panels.register()


def unregister():
    from . import operators, panels

    panels.unregister()
    operators.unregister()
