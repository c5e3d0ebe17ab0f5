"""Whitted's panels, and Blender's own panels enabled for the engine."""

from __future__ import annotations

import bpy

from . import compat, light, material, object, render

CLASSES = (*render.CLASSES, *light.CLASSES, *material.CLASSES, *object.CLASSES)


def register() -> None:
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    compat.register()


def unregister() -> None:
    compat.unregister()
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
