"""Render passes Whitted writes, chosen by the view layer's own pass toggles."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import bpy


@dataclass(frozen=True)
class PassSpec:
    name: str  # Blender's pass name
    channels: int
    chan_id: str
    kind: str  # register_pass type
    toggle: str | None  # ViewLayer property that asks for it; None = always


PASSES = (
    PassSpec("Combined", 4, "RGBA", "COLOR", None),
    PassSpec("Depth", 1, "Z", "VALUE", "use_pass_z"),
    PassSpec("Normal", 3, "XYZ", "VECTOR", "use_pass_normal"),
)


def enabled_passes(view_layer: bpy.types.ViewLayer) -> list[PassSpec]:
    """The passes a view layer asks for: Combined always, Depth and Normal by their toggles."""
    return [p for p in PASSES if p.toggle is None or getattr(view_layer, p.toggle, False)]


def register_passes(
    engine: bpy.types.RenderEngine, scene: bpy.types.Scene, view_layer: bpy.types.ViewLayer
) -> None:
    """``RenderEngine.update_render_passes``: tell Blender which passes will be written."""
    for spec in enabled_passes(view_layer):
        engine.register_pass(scene, view_layer, spec.name, spec.channels, spec.chan_id, spec.kind)
