"""Blender materials -> rows of the tracer's Materials table.

``material.whitted.source`` picks NODES (read the shader nodes, see shader_nodes.py) or
CUSTOM (the coefficients set in the Whitted material panel). Row 0 is the default
material, used for empty slots and objects without materials.
"""

from __future__ import annotations

import math

import numpy as np

from ..tracer.cryptomatte import name_id
from ..tracer.errors import SceneError
from ..tracer.scene import DisplacementMethod, FresnelMode, Materials, default_material
from ..tracer.textures import (
    AttributeTexture,
    Texture,
    TextureCoordinates,
    coordinate_kinds,
    leaves,
    shows_attribute,
    value_mean,
)
from .closures import to_row
from .cryptomatte import DEFAULT_SURFACE
from .displacement import DISPLACEMENT_COLUMNS, displacement_row, material_displacement
from .shader_nodes import material_closure
from .textures import ImageCache, TextureRef

# a row's texture indices: colour (Kd), normal map, roughness, alpha mask, bump height,
# displacement height, emission, mix factor
TEXTURE_COLUMNS = (
    "texture",
    "normal_texture",
    "roughness_texture",
    "alpha_texture",
    "bump_texture",
    "displacement_texture",
    "emission_texture",
    "mix_texture",
)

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
        "transmission": tuple(settings.transmission),
        "ior": float(settings.ior),
        "fresnel": int(FRESNEL[settings.fresnel]),
        "emission": tuple(settings.emission),
    }
    for key, value in row.items():
        values = value if isinstance(value, tuple) else (value,)
        if key != "name" and not all(math.isfinite(v) for v in values):
            raise SceneError(f"material '{material.name}': custom {key} is not a finite number")
    return row


def material_row(material, notes: list[str], images: ImageCache | None = None) -> dict:
    """The tracer row for one material (CUSTOM settings or its resolved shader nodes); its
    ``texture`` is the resolved (key, texture) or None."""
    settings = getattr(material, "whitted", None)
    images = ImageCache() if images is None else images
    if settings is not None and settings.source == "CUSTOM":
        row = custom_row(material)
    else:
        row = to_row(material_closure(material, notes, images), material.name)
    # the node tree's displacement shapes the surface whatever shades it, as in Cycles
    row.update(displacement_row(material_displacement(material, notes, images)))
    row["pass_index"] = int(getattr(material, "pass_index", 0))
    return row


def mask_mean(texture: Texture) -> float:
    """The mean opacity of an alpha mask (its mean colour's luminance, within [0, 1])."""
    return float(np.clip(value_mean(texture), 0.0, 1.0))


def lighting_radiance(materials: Materials, textures: list[Texture]) -> np.ndarray:
    """(n, 3) the radiance each material lights the scene with: its emission, times its
    alpha mask's mean opacity (a cut-out glows only where it is opaque)."""
    radiance = np.array(materials.emission, np.float64)
    for row in np.flatnonzero(materials.alpha_texture >= 0):
        radiance[row] *= mask_mean(textures[int(materials.alpha_texture[row])])
    return radiance


def attribute_rows(materials: Materials, textures: list[Texture]) -> np.ndarray:
    """Materials rows whose emission texture shows a colour attribute (their light is
    per triangle)."""
    ids = np.asarray(materials.emission_texture)
    rows = [row for row in np.flatnonzero(ids >= 0) if shows_attribute(textures[ids[row]])]
    return np.array(rows, np.int64)


class MaterialTable:
    """Collects the materials a scene uses; each Blender material gets one row."""

    HOLDOUT = "holdout"  # the index key of the holdout row (materials are keyed by pointer)

    def __init__(self, notes: list[str], images: ImageCache | None = None) -> None:
        self.notes = notes
        self.images = ImageCache() if images is None else images
        self.rows: list[dict] = [default_material()]
        self.lighting: list[np.ndarray] = [np.zeros(3)]  # per row: see :meth:`radiance`
        self.index: dict[int | str | tuple[str, int], int] = {}  # pointer, or a special row
        self.textures: list[Texture] = []  # what the rows' ``texture`` indices name
        self._texture_index: dict[int, int] = {}  # texture key -> index

    def row_of(self, material) -> int:
        """Row of a (possibly evaluated) material; 0 for None."""
        if material is None:
            return 0
        key = material.original.as_pointer()
        if key not in self.index:
            self.index[key] = self._add(material_row(material, self.notes, self.images))
        return self.index[key]

    def _add(self, row: dict) -> int:
        """Append ``row`` (its textures numbered), and for a per-hit Mix Shader the rows of
        the two shaders it mixes after it; its index."""
        index = len(self.rows)
        mix = row.pop("mix", None)
        for column in TEXTURE_COLUMNS:
            row[column] = self._number(row.get(column))
        self.rows.append(row)
        mask = row.get("alpha_texture", -1)
        glow = np.asarray(row["emission"], np.float64)
        self.lighting.append(glow * (mask_mean(self.textures[mask]) if mask >= 0 else 1.0))
        if mix is not None:
            first, second = mix  # by the row's mix_texture
            name = row["name"]
            shaders = (to_row(first, f"{name} (first)"), to_row(second, f"{name} (second)"))
            rows = tuple(
                self._add({**shader, "pass_index": row["pass_index"]}) for shader in shaders
            )
            self.rows[index]["mix_rows"] = rows
        return index

    def _mixed(self, row: int) -> list[int]:
        """``row`` and the rows its per-hit Mix Shaders mix, however deep."""
        found, pending = [], [row]
        while pending:
            current = pending.pop()
            found.append(current)
            if self.rows[current].get("mix_texture", -1) >= 0:
                pending += list(self.rows[current]["mix_rows"])
        return found

    def _number(self, ref: TextureRef | None) -> int:
        """The index of a resolved texture in :attr:`textures`; -1 for None."""
        if ref is None:
            return -1
        if ref.key not in self._texture_index:
            self._texture_index[ref.key] = len(self.textures)
            self.textures.append(ref.texture)
        return self._texture_index[ref.key]

    def radiance(self, row: int) -> np.ndarray:
        """The radiance (3,) materials-table ``row`` lights the scene with, W/(m^2 sr): its
        emission, times its alpha mask's mean opacity where it has one (taken once, when
        the row is made, not per object or instance that uses it)."""
        return self.lighting[row]

    def texture_coordinates(self, row: int) -> set[TextureCoordinates]:
        """The coordinate kinds the textures (colour, normal map, roughness) of
        materials-table ``row`` read."""
        ids = [self.rows[r].get(column, -1) for r in self._mixed(row) for column in TEXTURE_COLUMNS]
        return set().union(*(coordinate_kinds(self.textures[t]) for t in ids if t >= 0))

    def emission_scale(self, row: int) -> np.ndarray:
        """(3,) what lights the scene per unit of the emission texture's colour: the
        row's radiance over its texture's (floored) mean colour."""
        mean = np.asarray(self.rows[row].get("emission_mean", (1.0, 1.0, 1.0)), np.float64)
        return self.radiance(row) / np.where(mean > 0.0, mean, 1.0)

    def attribute_emission(self, row: int) -> Texture | None:
        """The emission texture of materials-table ``row`` when it shows a colour
        attribute (its light is then the meshes' colours, see objects._mesh_lights)."""
        texture = self.rows[row].get("emission_texture", -1)
        if texture < 0 or not shows_attribute(self.textures[texture]):
            return None
        return self.textures[texture]

    def color_layer(self, row: int) -> str:
        """The colour attribute the Color Attribute nodes of materials-table ``row`` name
        ("" for the render one, and for rows without such a node)."""
        values = self.rows[row]
        layers = [
            leaf.layer
            for mixed in self._mixed(row)
            for column in TEXTURE_COLUMNS
            if self.rows[mixed].get(column, -1) >= 0
            for leaf in leaves(self.textures[self.rows[mixed][column]])
            if isinstance(leaf, AttributeTexture) and leaf.layer
        ]
        named = list(dict.fromkeys(layers))
        if len(named) > 1:
            owner = f"material '{values.get('name', row)}'"
            note = f"{owner}: colour attributes {', '.join(named[1:])} read as {named[0]}"
            if note not in self.notes:
                self.notes.append(note)
        return named[0] if named else ""

    def moves_vertices(self, rows: np.ndarray) -> bool:
        """Whether a materials-table row of ``rows`` moves its meshes' vertices (a true
        displacement, engine.tracer.scene.Materials.moves_vertices)."""
        return any(
            self.rows[row].get("displacement_texture", -1) >= 0
            and self.rows[row].get("displacement_method", 0) != DisplacementMethod.BUMP
            for row in np.unique(rows)
        )

    def normal_mapped(self, row: int) -> bool:
        """Whether materials-table ``row`` has a normal map (its meshes need tangents)."""
        return self.rows[row].get("normal_texture", -1) >= 0

    def holdout_row(self, row: int = 0) -> int:
        """The row of holdout objects (Object Properties > Visibility > Holdout, or a view
        layer's holdout collection) with the material of ``row``: black, opaque, all
        holdout, whatever their materials, keeping the material's displacement (Cycles
        still displaces a holdout's surface): one row for all materials without one."""
        kept = {k: v for k, v in self.rows[row].items() if k in DISPLACEMENT_COLUMNS}
        key = (self.HOLDOUT, row) if kept.get("displacement_texture", -1) >= 0 else self.HOLDOUT
        if key not in self.index:
            self.index[key] = len(self.rows)
            self.rows.append(
                {
                    **default_material(),
                    "name": "holdout",
                    "ka": (0.0, 0.0, 0.0),
                    "kd": (0.0, 0.0, 0.0),
                    "holdout": 1.0,
                    **(kept if key != self.HOLDOUT else {}),
                }
            )
            self.lighting.append(np.zeros(3))
        return self.index[key]

    def catcher_row(self, row: int) -> int:
        """The row of a shadow catcher (Object Properties > Visibility > Shadow Catcher) with
        the material of ``row``: the same terms, marked as a catcher's (one per material)."""
        key = ("catcher", row)
        if key not in self.index:
            self.index[key] = len(self.rows)
            self.rows.append({**self.rows[row], "shadow_catcher": True})
            self.lighting.append(self.lighting[row])
        return self.index[key]

    def materials(self) -> Materials:
        table = Materials.from_rows(self.rows)
        names = [DEFAULT_SURFACE, *(row["name"] for row in self.rows[1:])]  # row 0: no material
        table.crypto = np.array([name_id(name) for name in names], np.float32)
        return table
