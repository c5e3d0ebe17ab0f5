"""Material panel: the Whitted coefficients, set directly (CUSTOM) or read from the nodes."""

from __future__ import annotations

import bpy

from ..engine.sync.materials import material_row
from ..engine.sync.textures import NoPixels
from ..engine.tracer.errors import SceneError
from ..engine.tracer.scene import FresnelMode
from ..engine.tracer.textures import Texture, TextureCoordinates, coordinate_kinds
from .base import WhittedPanel

CUSTOM_PROPS = (
    "ka",
    "kd",
    "ks",
    "shininess",
    "mirror",
    "alpha",
    "transmission",
    "ior",
    "fresnel",
    "emission",
)
ROW_LABELS = (
    ("ka", "Ambient"),
    ("kd", "Diffuse"),
    ("ks", "Specular"),
    ("shininess", "Shininess"),
    ("mirror", "Mirror"),
    ("alpha", "Alpha"),
    ("transmission", "Transmission"),
    ("ior", "IOR"),
    ("emission", "Emission"),
)


def _format(value) -> str:
    if isinstance(value, tuple):
        return "  ".join(f"{v:.3f}" for v in value)
    return f"{value:.3g}"


class MATERIAL_PT_whitted(WhittedPanel, bpy.types.Panel):
    bl_label = "Whitted"
    bl_context = "material"

    @classmethod
    def poll(cls, context) -> bool:
        return super().poll(context) and context.material is not None

    def draw(self, context) -> None:
        layout = self.property_layout()
        material = context.material
        settings = material.whitted
        layout.prop(settings, "source", expand=True)
        if settings.source == "CUSTOM":
            col = layout.column()
            for name in CUSTOM_PROPS:
                col.prop(settings, name)
            return
        self.draw_resolved(layout, material)

    @staticmethod
    def draw_resolved(layout, material) -> None:
        """The coefficients the node tree resolves to, read-only."""
        notes: list[str] = []
        try:
            row = material_row(material, notes, NoPixels())
        except SceneError as error:
            layout.label(text=str(error), icon="ERROR")
            return
        box = layout.box()
        col = box.column(align=True)
        for key, label in ROW_LABELS:
            split = col.split(factor=0.35)
            split.label(text=label)
            split.label(text=_format(row[key]))
        split = col.split(factor=0.35)
        split.label(text="Fresnel")
        split.label(text=FresnelMode(row["fresnel"]).name.title())
        for key, label in TEXTURE_LABELS:
            if row.get(key) is not None:
                split = col.split(factor=0.35)
                metal = key == "texture" and any(row.get("glossy_tint_mean", ()))
                split.label(text="Texture x reflection" if metal else label)
                split.label(text=texture_label(row[key].texture))
        for note in notes:
            box.label(text=note.split(": ", 1)[-1], icon="INFO")


COORDINATE_LABELS = {
    TextureCoordinates.UV: "UV",
    TextureCoordinates.GENERATED: "Generated",
    TextureCoordinates.OBJECT: "Object",
    TextureCoordinates.COLOR: "Color Attribute",
}


# the resolved row's textures, with what each drives
TEXTURE_LABELS = (
    ("texture", "Texture x Kd"),
    ("roughness_texture", "Roughness"),
    ("normal_texture", "Normal Map"),
    ("bump_texture", "Bump"),
    ("displacement_texture", "Displacement"),
    ("alpha_texture", "Alpha Mask"),
    ("mix_texture", "Shader Mix"),
)


def texture_label(texture: Texture) -> str:
    """What the panel shows for a texture: its name and the coordinates it reads."""
    kinds = ", ".join(COORDINATE_LABELS[kind] for kind in sorted(coordinate_kinds(texture)))
    return f"{texture.name} ({kinds})"


CLASSES = (MATERIAL_PT_whitted,)
