"""Light panel: Blender's light panel for custom engines draws only the type."""

from __future__ import annotations

import bpy

from .base import WhittedPanel


class DATA_PT_whitted_light(WhittedPanel, bpy.types.Panel):
    bl_label = "Light"
    bl_context = "data"

    @classmethod
    def poll(cls, context) -> bool:
        return super().poll(context) and context.light is not None

    def draw(self, context) -> None:
        light = context.light
        self.layout.row().prop(light, "type", expand=True)
        layout = self.property_layout()
        col = layout.column()
        # Temperature, exposure and normalize are newer than Blender 4.2 (the oldest supported).
        use_temperature = getattr(light, "use_temperature", False)
        if hasattr(light, "use_temperature"):
            row = col.row(align=True, heading="Temperature")
            row.prop(light, "use_temperature", text="")
            if hasattr(light, "temperature"):
                sub = row.row()
                sub.active = use_temperature
                sub.prop(light, "temperature", text="")
        col.prop(light, "color", text="Tint" if use_temperature else "Color")
        col.prop(light, "energy", text="Strength" if light.type == "SUN" else "Power")
        for name in ("exposure", "normalize"):
            if hasattr(light, name):
                col.prop(light, name)
        col.separator()
        if light.type in {"POINT", "SPOT"}:
            col.prop(light, "shadow_soft_size", text="Radius")
        if light.type == "SPOT":
            sub = col.column(align=True)
            sub.prop(light, "spot_size", text="Spot Size")
            sub.prop(light, "spot_blend", text="Blend", slider=True)
            col.prop(light, "show_cone")
        elif light.type == "SUN":
            col.prop(light, "angle")
        elif light.type == "AREA":
            col.prop(light, "shape")
            sub = col.column(align=True)
            if light.shape in {"SQUARE", "DISK"}:
                sub.prop(light, "size")
            else:
                sub.prop(light, "size", text="Size X")
                sub.prop(light, "size_y", text="Y")
        col.separator()
        col.prop(light, "use_shadow", text="Cast Shadow")


CLASSES = (DATA_PT_whitted_light,)
