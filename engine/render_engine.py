"""The WHITTED RenderEngine: a thin shell whose callbacks hand over to a RenderSession."""

from __future__ import annotations

import bpy

from .passes import register_passes
from .session import LAST_STATS, RenderSession
from .viewport import ViewportSession, view_of

__all__ = ["LAST_STATS", "WhittedRenderEngine", "register", "unregister"]

REDRAW_POLL_S = 0.05  # how often the viewport looks for a newer image while it refines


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
        self.drawn_version = -1  # of the viewport image last drawn
        self.polling = False  # a timer watches for newer viewport images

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
        self.drawn_version = -1 if snapshot is None else snapshot.version
        refining = self.viewport.refining  # before the version: a last image is then seen
        if (refining or self.viewport.version != self.drawn_version) and not self.polling:
            self.polling = True
            bpy.app.timers.register(self._redraw_if_new, first_interval=REDRAW_POLL_S)

    def _redraw_if_new(self) -> float | None:
        """A timer on Blender's main thread (the render thread never touches Blender): a
        redraw when the viewport has a newer image than the one drawn; it ends with the
        render, after asking once for the last image."""
        try:
            refining = self.viewport.refining  # before the version, as in view_draw
            if self.viewport.version != self.drawn_version:
                self.tag_redraw()
            if refining:
                return REDRAW_POLL_S
            self.polling = False
        except ReferenceError:  # Blender freed the engine
            pass
        return None

    def view_pause(self, context) -> None:
        self.viewport.pause()

    def view_resume(self, context) -> None:
        self.viewport.resume()

    def update_render_passes(self, scene=None, renderlayer=None) -> None:
        register_passes(self, scene, renderlayer)


def register() -> None:
    bpy.utils.register_class(WhittedRenderEngine)


def unregister() -> None:
    bpy.utils.unregister_class(WhittedRenderEngine)
