"""The WHITTED RenderEngine: a thin shell whose callbacks hand over to a RenderSession."""

from __future__ import annotations

import bpy

from .passes import register_passes
from .session import LAST_STATS, RenderSession

__all__ = ["LAST_STATS", "WhittedRenderEngine", "register", "unregister"]


class WhittedRenderEngine(bpy.types.RenderEngine):
    bl_idname = "WHITTED"
    bl_label = "Whitted"
    bl_use_preview = True
    bl_use_eevee_viewport = True

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.session = RenderSession(self)

    def render(self, depsgraph) -> None:
        self.session.render(depsgraph)

    def update_render_passes(self, scene=None, renderlayer=None) -> None:
        register_passes(self, scene, renderlayer)


def register() -> None:
    bpy.utils.register_class(WhittedRenderEngine)


def unregister() -> None:
    bpy.utils.unregister_class(WhittedRenderEngine)
