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
    toggle: str | None  # ViewLayer property (a dotted path) that asks for it; None = always
    aov: str | None = None  # the tracer's pass (engine.tracer.aovs); None: always traced
    offset: int = 0  # the first of the tracer pass's channels this one holds


PASSES = (
    PassSpec("Combined", 4, "RGBA", "COLOR", None),
    PassSpec("Depth", 1, "Z", "VALUE", "use_pass_z"),
    PassSpec("Mist", 1, "Z", "VALUE", "use_pass_mist", "mist"),
    PassSpec("Position", 3, "XYZ", "VECTOR", "use_pass_position", "position"),
    PassSpec("Normal", 3, "XYZ", "VECTOR", "use_pass_normal"),
    PassSpec("UV", 3, "UVA", "VECTOR", "use_pass_uv", "uv"),
    PassSpec("Object Index", 1, "X", "VALUE", "use_pass_object_index", "object_index"),
    PassSpec("Material Index", 1, "X", "VALUE", "use_pass_material_index", "material_index"),
    *(
        PassSpec(
            f"{lobe.title()} {part.title()}",
            3,
            "RGB",
            "COLOR",
            f"use_pass_{lobe}_{part}",
            f"{lobe}_{part}",
        )
        for lobe in ("diffuse", "glossy", "transmission")
        for part in ("direct", "indirect", "color")
    ),
    PassSpec("Emission", 3, "RGB", "COLOR", "use_pass_emit", "emission"),
    PassSpec("Environment", 3, "RGB", "COLOR", "use_pass_environment", "environment"),
    PassSpec("Ambient Occlusion", 3, "RGB", "COLOR", "use_pass_ambient_occlusion", "ao"),
    PassSpec(
        "Shadow Catcher", 3, "RGB", "COLOR", "cycles.use_pass_shadow_catcher", "shadow_catcher"
    ),
)


def _toggled(view_layer: bpy.types.ViewLayer, toggle: str) -> bool:
    """The view layer's property at the dotted path ``toggle`` (False where it is missing:
    ``cycles.*`` without the Cycles add-on)."""
    owner = view_layer
    *path, name = toggle.split(".")
    for part in path:
        owner = getattr(owner, part, None)
    return bool(getattr(owner, name, False))


CRYPTOMATTE = {"Object": "object", "Material": "material", "Asset": "asset"}


def crypto_levels(view_layer: bpy.types.ViewLayer) -> int:
    """(id, coverage) pairs the Cryptomatte passes hold: the view layer's Levels, at most 16,
    rounded up to whole RGBA passes of two pairs (as Cycles lays them out)."""
    return 2 * ((min(16, int(getattr(view_layer, "pass_cryptomatte_depth", 6))) + 1) // 2)


def enabled_passes(view_layer: bpy.types.ViewLayer) -> list[PassSpec]:
    """The passes a view layer asks for: Combined always, the others by their toggles."""
    specs = [p for p in PASSES if p.toggle is None or _toggled(view_layer, p.toggle)]
    for label, kind in CRYPTOMATTE.items():
        toggle = f"use_pass_cryptomatte_{kind}"
        if getattr(view_layer, toggle, False):
            specs += [
                PassSpec(
                    f"Crypto{label}{i:02d}", 4, "rgba", "COLOR", toggle, f"crypto_{kind}", 4 * i
                )
                for i in range(crypto_levels(view_layer) // 2)
            ]
    return specs


def traced_passes(view_layer: bpy.types.ViewLayer) -> tuple[str, ...]:
    """The tracer passes (``RenderSettings.passes``) the view layer's toggles ask for."""
    return tuple(dict.fromkeys(p.aov for p in enabled_passes(view_layer) if p.aov is not None))


def register_passes(
    engine: bpy.types.RenderEngine, scene: bpy.types.Scene, view_layer: bpy.types.ViewLayer
) -> None:
    """``RenderEngine.update_render_passes``: tell Blender which passes will be written."""
    for spec in enabled_passes(view_layer):
        engine.register_pass(scene, view_layer, spec.name, spec.channels, spec.chan_id, spec.kind)
