"""Blender's light and shadow linking (a light's receiver and blocker collections) -> which
objects a light reaches, and which cast its shadows.

As Blender's manual states it: with only included objects the light reaches (or is blocked
by) those alone, with only excluded ones all but those, with both the included minus the
excluded. Objects of a child collection take that collection's link state.
"""

from __future__ import annotations

import numpy as np


class LinkedObjects:
    """Gives every geometry object a light-linking number (by its original object's name, so
    instances of one object share it), and turns receiver collections into masks."""

    def __init__(self, active: bool) -> None:
        self.active = active  # a light in the scene links receivers
        self.ids: dict[str, int] = {}

    def id_of(self, obj) -> int:
        """The object's number; -1 when no light links receivers."""
        if not self.active:
            return -1
        return self.ids.setdefault(obj.original.name, len(self.ids))

    def linked(self, light_object, collection: str) -> np.ndarray | None:
        """(objects,) bool: which numbered objects the light's ``collection`` (its
        "receiver_collection" or "blocker_collection") links; None without one: all."""
        linking = getattr(light_object, "light_linking", None)
        chosen = None if linking is None else getattr(linking, collection, None)
        if chosen is None:
            return None
        include, exclude = link_states(chosen)
        mask = np.zeros(len(self.ids), bool)
        for name, number in self.ids.items():
            mask[number] = (name in include if include else True) and name not in exclude
        return mask


def uses_light_linking(depsgraph) -> bool:
    """Whether a light of the scene has a receiver or blocker collection."""
    return any(
        obj.type == "LIGHT"
        and (obj.light_linking.receiver_collection or obj.light_linking.blocker_collection)
        for obj in depsgraph.objects
    )


def link_states(collection) -> tuple[set[str], set[str]]:
    """The names of the objects a linking collection includes and excludes (objects of its
    child collections, at any depth, with the state of the child at the top)."""
    include: set[str] = set()
    exclude: set[str] = set()
    for obj, link in zip(collection.objects, collection.collection_objects, strict=True):
        (include if link.light_linking.link_state == "INCLUDE" else exclude).add(obj.name)
    for child, link in zip(collection.children, collection.collection_children, strict=True):
        names = {obj.name for obj in child.all_objects}
        (include if link.light_linking.link_state == "INCLUDE" else exclude).update(names)
    return include, exclude
