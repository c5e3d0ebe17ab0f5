"""The add-on registers as an extension would, and without embreex."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import bpy
from blender_support import ROOT, install_and_render


def test_engine_and_settings_are_registered(addon):
    bpy.ops.wm.read_factory_settings(use_empty=True)  # the defaults, whatever ran before
    scene = bpy.context.scene
    scene.render.engine = "WHITTED"
    assert scene.render.engine == "WHITTED"
    assert scene.whitted.samples >= 1 and scene.whitted.pixel_filter == "BLACKMAN_HARRIS"
    material = bpy.data.materials.new("registered")
    assert material.whitted.source == "NODES"
    assert bpy.data.objects.new("o", None).whitted.analytic_sphere is False


def test_blender_panels_are_shared_and_released_on_unregister(addon):
    assert "WHITTED" in bpy.types.RENDER_PT_format.COMPAT_ENGINES
    assert "WHITTED" in bpy.types.EEVEE_MATERIAL_PT_surface.COMPAT_ENGINES
    assert "WHITTED" in bpy.types.DATA_PT_camera_dof_aperture.COMPAT_ENGINES  # simulated
    addon.unregister()
    try:
        assert "WHITTED" not in bpy.types.RENDER_PT_format.COMPAT_ENGINES
        assert not hasattr(bpy.types.Scene, "whitted")
    finally:
        addon.register()
    assert "WHITTED" in bpy.types.RENDER_PT_format.COMPAT_ENGINES


def test_addon_registers_without_embreex_and_render_names_it():
    script = textwrap.dedent(f"""
        import sys
        class Block:
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] == "embreex":
                    raise ModuleNotFoundError("No module named 'embreex'", name="embreex")
        sys.meta_path.insert(0, Block())
        sys.path.insert(0, {str(ROOT / "tests")!r})
        import bpy, blender_support as bs
        bs.load_addon()
        assert "embreex" not in sys.modules
        scene = bs.new_scene(size=(8, 8))
        bs.add_camera(scene)
        bs.add_mesh(scene, "cube")
        try:
            bpy.ops.render.render()
        except RuntimeError as error:
            print("REPORTED:", error)
    """)
    run = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120, check=False
    )
    assert run.returncode == 0, run.stderr
    assert "REPORTED:" in run.stdout and "embreex" in run.stdout
    assert "Traceback" not in run.stdout + run.stderr


def test_built_extension_installs_enables_and_renders(tmp_path):
    import bpy as blender

    tool = (
        Path(blender.utils.system_resource("SCRIPTS"))
        / "addons_core"
        / "bl_pkg"
        / "cli"
        / "blender_ext.py"
    )
    build = subprocess.run(
        [
            sys.executable,
            str(tool),
            "build",
            "--source-dir",
            str(ROOT),
            "--output-dir",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert build.returncode == 0, build.stdout + build.stderr
    archive = tmp_path / "whitted-0.1.0.zip"
    names = zipfile.ZipFile(archive).namelist()
    assert "blender_manifest.toml" in names
    assert not any(n.startswith(("tests/", "tools/", "wheels/", "dist/")) for n in names), names
    run = install_and_render(archive, tmp_path / "user")
    assert "RENDERED" in run.stdout, run.stdout + run.stderr
