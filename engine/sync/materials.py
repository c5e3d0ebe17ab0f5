"""Blender materials -> rows of the tracer's Materials table.

``material.whitted.source`` picks NODES (read the shader nodes, see shader_nodes.py) or
CUSTOM (the coefficients set in the Whitted material panel). Row 0 is the default
material, used for empty slots and objects without materials.
"""

from __future__ import annotations

import math

from ..tracer.errors import SceneError
from ..tracer.scene import FresnelMode, Materials, default_material
from .closures import to_row
from .shader_nodes import material_closure

FRESNEL = {
    "CONSTANT": FresnelMode.CONSTANT,
    "EXACT": FresnelMode.EXACT,
    "SCHLICK": FresnelMode.SCHLICK,
}


def custom_row(material) -> dict:
    """The row set directly in the material's Whitted panel."""
    settings = material.whitted
    row = {
        "name": material.name,
        "ka": tuple(settings.ka),
        "kd": tuple(settings.kd),
        "ks": tuple(settings.ks),
        "shininess": float(settings.shininess),
        "mirror": tuple(settings.mirror),
        "alpha": float(settings.alpha),
        "ior": float(settings.ior),
        "fresnel": int(FRESNEL[settings.fresnel]),
        "emission": tuple(settings.emission),
    }
    for key, value in row.items():
        values = value if isinstance(value, tuple) else (value,)
        if key != "name" and not all(math.isfinite(v) for v in values):
            raise SceneError(f"material '{material.name}': custom {key} is not a finite number")
    return row


def material_row(material, notes: list[str]) -> dict:
    """The tracer row for one material (CUSTOM settings or its resolved shader nodes)."""
    settings = getattr(material, "whitted", None)
    if settings is not None and settings.source == "CUSTOM":
        return custom_row(material)
    return to_row(material_closure(material, notes), material.name)


class MaterialTable:
    """Collects the materials a scene uses; each Blender material gets one row."""

    def __init__(self, notes: list[str]) -> None:
        self.notes = notes
        self.rows: list[dict] = [default_material()]
        self.index: dict[int, int] = {}

    def row_of(self, material) -> int:
        """Row of a (possibly evaluated) material; 0 for None."""
        if material is None:
            return 0
        key = material.original.as_pointer()
        if key not in self.index:
            self.index[key] = len(self.rows)
            self.rows.append(material_row(material, self.notes))
        return self.index[key]

    def materials(self) -> Materials:
        return Materials.from_rows(self.rows)
