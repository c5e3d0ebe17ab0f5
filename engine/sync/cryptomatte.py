"""Cryptomatte names of what a render shows, and the manifests Blender's compositor reads.

Names are as Cycles hashes them: an object's own name (an instance's, not its
instancer's), its asset (the topmost parent's name), a material's name, and
``default_surface`` for faces without a material.
"""

from __future__ import annotations

import json

from ..tracer.cryptomatte import manifest, name_hash, name_id

DEFAULT_SURFACE = "default_surface"  # Cycles' name for faces without a material
KINDS = ("object", "material", "asset")


def asset_name(obj) -> str:
    """The name of the object's topmost parent (the object's own without one)."""
    while obj.parent is not None:
        obj = obj.parent
    return obj.name


def object_ids(obj) -> tuple[float, float]:
    """The object's Cryptomatte object and asset ids."""
    return name_id(obj.name), name_id(asset_name(obj))


def material_name(material) -> str:
    return DEFAULT_SURFACE if material is None else material.name


def manifests(depsgraph, geometry_types: set[str]) -> dict[str, dict[str, str]]:
    """Per kind, name -> hash of every object, material and asset the render can show."""
    names: dict[str, list[str]] = {kind: [] for kind in KINDS}
    for instance in depsgraph.object_instances:
        obj = instance.object
        if not instance.show_self or obj.type not in geometry_types:
            continue
        names["object"].append(obj.name)
        names["asset"].append(asset_name(obj))
        slots = [slot.material for slot in obj.material_slots] or [None]
        names["material"] += [material_name(material) for material in slots]
    return {kind: manifest(found) for kind, found in names.items()}


def stamp_manifests(result, layer: str, kinds: list[str], found: dict[str, dict[str, str]]) -> None:
    """Write Cryptomatte's metadata into a render result (``RenderResult.stamp_data_add_field``),
    as Cycles does: per pass, its name, hash and conversion and the manifest."""
    for kind in kinds:
        name = f"{layer}.Crypto{kind.title()}"
        prefix = f"cryptomatte/{name_hash(name):08x}"[:19] + "/"
        result.stamp_data_add_field(prefix + "name", name)
        result.stamp_data_add_field(prefix + "hash", "MurmurHash3_32")
        result.stamp_data_add_field(prefix + "conversion", "uint32_to_float32")
        result.stamp_data_add_field(
            prefix + "manifest", json.dumps(found[kind], separators=(",", ":"))
        )
