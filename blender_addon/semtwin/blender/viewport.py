"""What a person sees after building the rig: every 3D viewport looks at the stage and the
manipulators from the overview camera's place, in solid shading with the objects' colours (the
proximity warnings' orange and red)."""

import bpy

OVERVIEW = "camera:overview"


def show_rig(context):
    camera = context.scene.objects.get(OVERVIEW)
    if camera is None or context.screen is None:
        return
    for area in context.screen.areas:
        if area.type != "VIEW_3D":
            continue
        space = area.spaces.active
        space.clip_start, space.clip_end = 0.5, 5000.0  # the rig's units are mm
        space.shading.type = "SOLID"
        space.shading.color_type = "OBJECT"
        space.lens = camera.data.lens
        r3d = space.region_3d
        r3d.view_perspective = "PERSP"
        r3d.view_matrix = camera.matrix_world.inverted()
        area.tag_redraw()
