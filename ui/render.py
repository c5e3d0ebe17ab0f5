"""Render Properties and View Layer panels of the Whitted engine."""

from __future__ import annotations

from typing import ClassVar

import bpy

from .base import WhittedPanel


class RENDER_PT_whitted_sampling(WhittedPanel, bpy.types.Panel):
    bl_label = "Sampling"
    bl_context = "render"

    def draw(self, context) -> None:
        layout = self.property_layout()
        settings = context.scene.whitted
        col = layout.column(align=True)
        col.prop(settings, "samples", text="Render Samples")
        col.prop(settings, "viewport_samples")
        col.prop(settings, "adaptive_threshold")
        col.prop(settings, "shadow_samples")
        layout.prop(settings, "seed")


class RENDER_PT_whitted_rays(WhittedPanel, bpy.types.Panel):
    bl_label = "Ray Tracing"
    bl_context = "render"

    def draw(self, context) -> None:
        layout = self.property_layout()
        settings = context.scene.whitted
        col = layout.column(align=True)
        col.prop(settings, "max_depth")
        col.prop(settings, "min_contribution")
        layout.prop(settings, "ambient_factor")
        col = layout.column(align=True)
        col.prop(settings, "ambient_occlusion_samples", text="Ambient Occlusion")
        world = context.scene.world
        if world is not None:
            sub = col.column()
            sub.active = settings.ambient_occlusion_samples > 0
            sub.prop(world.light_settings, "distance", text="Distance")


class RENDER_PT_whitted_film(WhittedPanel, bpy.types.Panel):
    bl_label = "Film"
    bl_context = "render"
    bl_options: ClassVar[set[str]] = {"DEFAULT_CLOSED"}

    def draw(self, context) -> None:
        layout = self.property_layout()
        settings = context.scene.whitted
        layout.prop(settings, "pixel_filter")
        layout.prop(settings, "filter_width")
        layout.prop(context.scene.render, "film_transparent", text="Transparent")


class RENDER_PT_whitted_motion_blur(WhittedPanel, bpy.types.Panel):
    bl_label = "Motion Blur"
    bl_context = "render"
    bl_options: ClassVar[set[str]] = {"DEFAULT_CLOSED"}

    def draw_header(self, context) -> None:
        self.layout.prop(context.scene.render, "use_motion_blur", text="")

    def draw(self, context) -> None:
        layout = self.property_layout()
        render = context.scene.render
        layout.active = render.use_motion_blur
        col = layout.column()
        col.prop(render, "motion_blur_position", text="Position")
        col.prop(render, "motion_blur_shutter")
        col.prop(context.scene.whitted, "shutter_instants")


class RENDER_PT_whitted_curves(WhittedPanel, bpy.types.Panel):
    bl_label = "Curves"
    bl_context = "render"
    bl_options: ClassVar[set[str]] = {"DEFAULT_CLOSED"}

    def draw(self, context) -> None:
        layout = self.property_layout()
        settings = context.scene.whitted
        col = layout.column(align=True)
        col.prop(settings, "hair_sides")
        col.prop(settings, "hair_subdivisions")


class RENDER_PT_whitted_performance(WhittedPanel, bpy.types.Panel):
    bl_label = "Performance"
    bl_context = "render"
    bl_options: ClassVar[set[str]] = {"DEFAULT_CLOSED"}

    def draw(self, context) -> None:
        layout = self.property_layout()
        settings = context.scene.whitted
        layout.prop(settings, "threads")
        layout.prop(settings, "workers")
        layout.prop(settings, "tile_size")


class VIEWLAYER_PT_whitted_passes(WhittedPanel, bpy.types.Panel):
    bl_label = "Passes"
    bl_context = "view_layer"

    def draw(self, context) -> None:
        layout = self.property_layout()
        view_layer = context.view_layer
        col = layout.column(heading="Include", align=True)
        col.prop(view_layer, "use_pass_combined")
        col.prop(view_layer, "use_pass_z")
        col.prop(view_layer, "use_pass_mist")
        col.prop(view_layer, "use_pass_position")
        col.prop(view_layer, "use_pass_normal")
        col.prop(view_layer, "use_pass_uv")
        col = layout.column(heading="Indexes", align=True)
        col.prop(view_layer, "use_pass_object_index")
        col.prop(view_layer, "use_pass_material_index")
        for lobe in ("diffuse", "glossy", "transmission"):
            col = layout.column(heading=lobe.title(), align=True)
            col.prop(view_layer, f"use_pass_{lobe}_direct", text="Direct")
            col.prop(view_layer, f"use_pass_{lobe}_indirect", text="Indirect")
            col.prop(view_layer, f"use_pass_{lobe}_color", text="Color")
        col = layout.column(heading="Other", align=True)
        col.prop(view_layer, "use_pass_emit", text="Emission")
        col.prop(view_layer, "use_pass_environment")
        col.prop(view_layer, "use_pass_ambient_occlusion", text="Ambient Occlusion")
        if hasattr(view_layer, "cycles"):  # Cycles keeps the Shadow Catcher pass's toggle
            col.prop(view_layer.cycles, "use_pass_shadow_catcher")


CLASSES = (
    RENDER_PT_whitted_sampling,
    RENDER_PT_whitted_rays,
    RENDER_PT_whitted_film,
    RENDER_PT_whitted_motion_blur,
    RENDER_PT_whitted_curves,
    RENDER_PT_whitted_performance,
    VIEWLAYER_PT_whitted_passes,
)
