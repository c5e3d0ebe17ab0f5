"""Blender's own panels shown for Whitted, by adding the engine to their COMPAT_ENGINES.

An explicit list (as Hydra Storm keeps one): names missing from this Blender version are
skipped, and the engine is removed again on unregister.
"""

from __future__ import annotations

import bpy

from .base import ENGINE

PANELS = (
    # Render and Output properties
    "RENDER_PT_format",
    "RENDER_PT_format_presets",
    "RENDER_PT_frame_range",
    "RENDER_PT_time_stretching",
    "RENDER_PT_stereoscopy",
    "RENDER_PT_output",
    "RENDER_PT_output_views",
    "RENDER_PT_output_color_management",
    "RENDER_PT_output_pixel_density",
    "RENDER_PT_encoding",
    "RENDER_PT_encoding_video",
    "RENDER_PT_encoding_audio",
    "RENDER_PT_stamp",
    "RENDER_PT_stamp_note",
    "RENDER_PT_stamp_burn",
    "RENDER_PT_post_processing",
    "RENDER_PT_color_management",
    "RENDER_PT_color_management_display_settings",
    "RENDER_PT_color_management_working_space",
    "RENDER_PT_color_management_advanced",
    "RENDER_PT_color_management_curves",
    "RENDER_PT_color_management_white_balance",
    # View layer
    "VIEWLAYER_PT_context_layer",
    "VIEWLAYER_PT_layer",
    "VIEWLAYER_PT_layer_passes_cryptomatte",
    # Camera
    "DATA_PT_context_camera",
    "DATA_PT_lens",
    "DATA_PT_camera",
    "CAMERA_PT_presets",
    "DATA_PT_camera_dof",
    "DATA_PT_camera_dof_aperture",
    "DATA_PT_camera_stereoscopy",
    "DATA_PT_camera_safe_areas",
    "CAMERA_PT_safe_areas_presets",
    "DATA_PT_camera_safe_areas_center_cut",
    "DATA_PT_camera_background_image",
    "DATA_PT_camera_display",
    "DATA_PT_camera_display_composition_guides",
    "DATA_PT_camera_animation",
    "DATA_PT_custom_props_camera",
    # World
    "WORLD_PT_context_world",
    "EEVEE_WORLD_PT_surface",
    "EEVEE_WORLD_PT_mist",
    "WORLD_PT_animation",
    "WORLD_PT_custom_props",
    # Material
    "MATERIAL_PT_preview",
    "EEVEE_MATERIAL_PT_context_material",
    "EEVEE_MATERIAL_PT_surface",
    "EEVEE_MATERIAL_PT_settings",  # Pass Index
    "MATERIAL_PT_animation",
    "MATERIAL_PT_custom_props",
    # Light
    "DATA_PT_context_light",
    "DATA_PT_preview",
    "DATA_PT_light_animation",
    "DATA_PT_custom_props_light",
    # Mesh and object
    "DATA_PT_context_mesh",
    "DATA_PT_vertex_groups",
    "DATA_PT_shape_keys",
    "DATA_PT_uv_texture",
    "DATA_PT_vertex_colors",
    "DATA_PT_mesh_attributes",
    "DATA_PT_customdata",
    "DATA_PT_remesh",
    "DATA_PT_texture_space",
    "DATA_PT_mesh_animation",
    "DATA_PT_custom_props_mesh",
    "OBJECT_PT_visibility",
    "OBJECT_PT_custom_props",
)


def compatible_panels() -> list[type]:
    """The listed panel classes that exist in this Blender and have COMPAT_ENGINES."""
    panels = (getattr(bpy.types, name, None) for name in PANELS)
    return [p for p in panels if p is not None and hasattr(p, "COMPAT_ENGINES")]


def register() -> None:
    for panel in compatible_panels():
        panel.COMPAT_ENGINES.add(ENGINE)


def unregister() -> None:
    for panel in compatible_panels():
        panel.COMPAT_ENGINES.discard(ENGINE)
