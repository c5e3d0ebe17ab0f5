"""Whitted: a Whitted-style ray-tracing render engine for Blender."""

from . import ui
from .engine import properties, render_engine


def register() -> None:
    properties.register()
    render_engine.register()
    ui.register()


def unregister() -> None:
    ui.unregister()
    render_engine.unregister()
    properties.unregister()
