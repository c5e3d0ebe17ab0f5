"""Shared panel mixin: shown only when the Whitted engine is active."""

from __future__ import annotations

from typing import ClassVar

ENGINE = "WHITTED"


class WhittedPanel:
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    COMPAT_ENGINES: ClassVar[set[str]] = {ENGINE}

    @classmethod
    def poll(cls, context) -> bool:
        return context.engine in cls.COMPAT_ENGINES

    def property_layout(self):
        """The panel's layout in Blender's property-split style (labels left, no decorators)."""
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        return layout
