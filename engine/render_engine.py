"""The WHITTED RenderEngine: a thin shell whose callbacks hand over to a RenderSession."""

from __future__ import annotations

import bpy

from .passes import register_passes
from .session import LAST_STATS, RenderSession
from .viewport import ViewportSession, view_of

__all__ = ["LAST_STATS", "WhittedRenderEngine", "register", "unregister"]


class WhittedRenderEngine(bpy.types.RenderEngine):
    bl_idname = "WHITTED"
    bl_label = "Whitted"
    bl_use_preview = True
    bl_use_eevee_viewport = True

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.session = RenderSession(self)
        self.viewport = ViewportSession()
        self.display = None  # the viewport's texture, made in the first view_draw

    def __del__(self) -> None:
        try:
            self.viewport.stop()
        except (AttributeError, ReferenceError):  # never built, or Blender freed it first
            pass

    def render(self, depsgraph) -> None:
        self.session.render(depsgraph)

    def view_update(self, context, depsgraph) -> None:
        space = context.space_data
        local = space.camera if space.use_local_camera else None
        self.viewport.update(depsgraph, local or depsgraph.scene.camera)

    def view_draw(self, context, depsgraph) -> None:
        scene = depsgraph.scene
        region = context.region
        view = view_of(region, context.region_data, self.get_preview_pixel_size(scene))
        snapshot = self.viewport.draw(view)
        if snapshot is not None and snapshot.rgba is not None:
            if self.display is None:
                from .display import Display  # the GPU module, in a viewport only

                self.display = Display()
            self.bind_display_space_shader(scene)
            self.display.draw(snapshot, region.width, region.height)
            self.unbind_display_space_shader()
        self.update_stats("", self.viewport.status())
        if self.viewport.refining:
            self.tag_redraw()  # polled: the render thread never touches Blender

    def view_pause(self, context) -> None:
        self.viewport.stop()

    def view_resume(self, context) -> None:
        self.viewport.resume()

    def update_render_passes(self, scene=None, renderlayer=None) -> None:
        register_passes(self, scene, renderlayer)


def register() -> None:
    bpy.utils.register_class(WhittedRenderEngine)


def unregister() -> None:
    bpy.utils.unregister_class(WhittedRenderEngine)
