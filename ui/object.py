"""Object panel: ray visibility, shadow catcher and holdout, and the analytic-sphere option."""

from __future__ import annotations

import bpy

from .base import WhittedPanel


class OBJECT_PT_whitted(WhittedPanel, bpy.types.Panel):
    bl_label = "Whitted"
    bl_context = "object"

    @classmethod
    def poll(cls, context) -> bool:
        obj = context.object
        return super().poll(context) and obj is not None and obj.type != "LIGHT"

    def draw(self, context) -> None:
        layout = self.property_layout()
        obj = context.object
        col = layout.column(heading="Ray Visibility")
        col.prop(obj, "visible_camera", text="Camera")
        col.prop(obj, "visible_shadow", text="Shadow")
        col.prop(obj, "visible_glossy", text="Glossy")
        col.prop(obj, "visible_transmission", text="Transmission")
        col = layout.column(heading="Mask")
        col.prop(obj, "is_shadow_catcher")
        col.prop(obj, "is_holdout")
        if obj.type == "MESH":
            layout.prop(obj.whitted, "analytic_sphere")


CLASSES = (OBJECT_PT_whitted,)
