"""Tiny .blend files for the command-line tests: ``python cli_scenes.py KIND OUT.blend [MARKER_DIR]``.

KIND is ``plain`` (camera, floor, point light), ``no_camera``, ``clipped`` (a camera whose clip
end lies before its clip start, which the engine rejects), or ``scripted`` (plain plus a text block registered to run on load and a Python
driver, each writing a marker file when run).
"""

from __future__ import annotations

import sys
from pathlib import Path

import bpy


def plain() -> bpy.types.Scene:
    """A 32x24 scene: a floor plane seen by a camera, lit by a point light."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = 32, 24
    scene.render.resolution_percentage = 100
    bpy.ops.mesh.primitive_plane_add(size=4.0)
    light = bpy.data.objects.new("Light", bpy.data.lights.new("Light", "POINT"))
    light.data.energy = 200.0
    light.location = (0.0, 0.0, 2.0)
    scene.collection.objects.link(light)
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.location = (0.0, 0.0, 3.0)
    scene.collection.objects.link(camera)
    scene.camera = camera
    return scene


def no_camera() -> bpy.types.Scene:
    scene = plain()
    bpy.data.objects.remove(scene.camera)
    return scene


def clipped() -> bpy.types.Scene:
    scene = plain()
    scene.camera.data.clip_start, scene.camera.data.clip_end = 10.0, 1.0
    return scene


def scripted(marker_dir: Path) -> bpy.types.Scene:
    """Plain scene whose stored scripts would write ``text_ran`` and ``driver_ran``."""
    scene = plain()
    text = bpy.data.texts.new("on_load.py")
    text.write(f"import pathlib\npathlib.Path({str(marker_dir / 'text_ran')!r}).touch()\n")
    text.use_module = True
    marker = str(marker_dir / "driver_ran")
    driver = scene.camera.driver_add("location", 0).driver
    driver.type = "SCRIPTED"
    driver.expression = f"__import__('pathlib').Path({marker!r}).touch() or 0.0"
    return scene


def main(kind: str, out: str, marker_dir: str = "") -> None:
    if kind == "scripted":
        scripted(Path(marker_dir))
    else:
        {"plain": plain, "no_camera": no_camera, "clipped": clipped}[kind]()
    bpy.ops.wm.save_as_mainfile(filepath=out, compress=True)


if __name__ == "__main__":
    main(*sys.argv[1:])
