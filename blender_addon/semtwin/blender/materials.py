"""The set-up's material hints as Principled BSDF materials."""

import bpy

DEFAULT_NAME = "semtwin_default"


def material(setup_material=None):
    """The Blender material for a set-up material (or the neutral default), made once per name."""
    name = "semtwin:" + (setup_material.name if setup_material else DEFAULT_NAME)
    existing = bpy.data.materials.get(name)
    if existing:
        return existing
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    bsdf = mat.node_tree.nodes.get("Principled BSDF")
    color = tuple(setup_material.color) if setup_material else (0.8, 0.8, 0.8)
    bsdf.inputs["Base Color"].default_value = (*color, 1.0)
    mat.diffuse_color = (*color, 1.0)  # what the solid viewport shows
    if setup_material:
        bsdf.inputs["Roughness"].default_value = setup_material.roughness
        bsdf.inputs["Metallic"].default_value = setup_material.metallic
        if setup_material.emission > 0:
            bsdf.inputs["Emission"].default_value = (*color, 1.0)
            bsdf.inputs["Emission Strength"].default_value = setup_material.emission
    return mat
