"""``./whitted package``: the zip bundles embreex, and installed into a fresh Blender profile the
extension imports that bundled embreex (not the venv's) and renders."""

from __future__ import annotations

import importlib.util
import platform
import sys
import tomllib
import zipfile

import pytest
from blender_support import install_and_render
from cli_support import ROOT, run_cli_command

LINUX_WHEEL = "embreex-4.4.0.post1-cp313-cp313-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl"


def packager():
    """tools/package.py, imported by path (it is not part of the add-on)."""
    spec = importlib.util.spec_from_file_location("whitted_package", ROOT / "tools" / "package.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.skipif(
    sys.platform != "linux" or platform.machine() != "x86_64",
    reason="installs the linux-x64 zip, so needs a linux-x64 host",
)
def test_linux_package_bundles_embreex_and_renders_with_it_once_installed(tmp_path):
    tools = packager()
    try:  # the wheels are cached in ./wheels; the first run downloads them
        tools.fetch_wheels(["linux-x64"])
    except tools.DownloadError as error:
        pytest.skip(f"embreex wheels neither in ./wheels nor downloadable: {error}")
    result = run_cli_command(
        "package", "--platform", "linux-x64", "-o", tmp_path / "dist", cwd=ROOT
    )
    assert result.returncode == 0, result.stderr
    version = tomllib.loads((ROOT / "blender_manifest.toml").read_text())["version"]
    archive = tmp_path / "dist" / f"whitted-{version}-linux_x64.zip"
    assert str(archive) in result.stdout
    names = zipfile.ZipFile(archive).namelist()
    wheels = sorted(name for name in names if name.endswith(".whl"))
    assert wheels == [f"wheels/{LINUX_WHEEL.replace('cp313', 'cp311')}", f"wheels/{LINUX_WHEEL}"]
    assert not any(name.startswith(("tests/", "tools/", "dist/")) for name in names), names

    run = install_and_render(archive, tmp_path / "user", only_bundled_embreex=True)
    assert "RENDERED" in run.stdout, run.stdout + run.stderr
    site = tmp_path / "user" / "extensions" / ".local" / "lib" / "python3.13" / "site-packages"
    assert f"EMBREEX {site / 'embreex' / '__init__.py'}" in run.stdout.splitlines(), run.stdout
