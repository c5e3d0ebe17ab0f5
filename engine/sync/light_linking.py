"""Blender's light and shadow linking (a light's receiver and blocker collections) -> which
objects a light reaches, and which cast its shadows.

As Blender resolves a linking collection: its child collections' objects take the child's
link state, then its own objects their own, the last state of an object winning; if any
object ends included, the light reaches (or is blocked by) the included ones only, else
all but the excluded. An instance follows its instancer when the instancer is in one of
the scene's linking collections (as Cycles checks the instancer first), else its own
object. Objects are told apart by their full names (library included).
"""

from __future__ import annotations

import numpy as np

INCLUDE, EXCLUDE = "INCLUDE", "EXCLUDE"
COLLECTIONS = ("receiver_collection", "blocker_collection")


class LinkedObjects:
    """Numbers the geometry of a sync for light linking: one number per pair of keys (the
    object, or its instancer, that decides its receiving and its blocking), and turns each
    light's collections into masks over the numbers."""

    def __init__(self, depsgraph) -> None:
        # the objects named by any light's linking collections, per collection kind
        self.named = {kind: set() for kind in COLLECTIONS}
        for obj in depsgraph.objects:
            if obj.type == "LIGHT":
                for kind in COLLECTIONS:
                    collection = getattr(obj.light_linking, kind, None)
                    if collection is not None:
                        self.named[kind].update(link_states(collection))
        self.ids: dict[tuple[str, str], int] = {}

    def id_of(self, instance) -> int:
        """The number of a geometry instance (a depsgraph ObjectInstance)."""
        own = instance.object.original.name_full
        parent = instance.parent.original.name_full if instance.is_instance else None
        keys = tuple(
            parent if parent is not None and parent in self.named[kind] else own
            for kind in COLLECTIONS
        )
        return self.ids.setdefault(keys, len(self.ids))

    def linked(self, light_object, kind: str) -> np.ndarray | None:
        """(objects,) bool: which numbered objects the light's ``kind`` collection
        ("receiver_collection" or "blocker_collection") links; None without one: all."""
        linking = getattr(light_object, "light_linking", None)
        collection = None if linking is None else getattr(linking, kind, None)
        if collection is None:
            return None
        states = link_states(collection)
        include_mode = INCLUDE in states.values()
        position = COLLECTIONS.index(kind)
        mask = np.zeros(len(self.ids), bool)
        for keys, number in self.ids.items():
            state = states.get(keys[position])
            mask[number] = state == INCLUDE if include_mode else state != EXCLUDE
        return mask


def link_states(collection) -> dict[str, str]:
    """Full object name -> link state in a linking collection: each child collection's
    objects (at any depth) take the child's state, then the collection's own objects
    theirs, later entries overriding earlier ones, as Blender resolves them."""
    states: dict[str, str] = {}
    for child, link in zip(collection.children, collection.collection_children, strict=True):
        for obj in child.all_objects:
            states[obj.name_full] = link.light_linking.link_state
    for obj, link in zip(collection.objects, collection.collection_objects, strict=True):
        states[obj.name_full] = link.light_linking.link_state
    return states
