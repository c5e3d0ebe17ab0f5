"""``./whitted package``: build installable extension zips with embreex bundled as wheels.

Downloads the pinned embreex wheels (cp311 for Blender 4.2-5.0, cp313 for Blender 5.1+) into the
gitignored ./wheels cache, stages a copy of the add-on whose manifest lists them, and runs Blender's
extension builder (blender_ext.py from the venv's bpy) with --split-platforms, which writes one
``whitted-<version>-<platform>.zip`` per platform holding only that platform's wheels. numpy is not
bundled: Blender ships it. The committed blender_manifest.toml stays wheel-free.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import re
import shutil
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
WHEEL_CACHE = ROOT / "wheels"
DIST = ROOT / "dist"
MANIFEST = "blender_manifest.toml"

EMBREEX, EMBREEX_VERSION = "embreex", "4.4.0.post1"
# Blender 4.2-5.0 embed Python 3.11, Blender 5.1+ Python 3.13: ship a wheel for each.
PYTHONS = ("3.11", "3.13")
# Blender platform -> pip's --platform for its embreex wheel (the macOS wheels need macOS 13+).
PIP_PLATFORMS = {
    "linux-x64": "manylinux_2_28_x86_64",
    "macos-arm64": "macosx_13_0_arm64",
    "macos-x64": "macosx_13_0_x86_64",
    "windows-x64": "win_amd64",
}


class PackageError(Exception):
    """A step failed; the message says which and why."""


class DownloadError(PackageError):
    """A wheel is neither cached nor downloadable (e.g. no network)."""


def wheel_platform(wheel: Path) -> str | None:
    """The Blender platform of a wheel file name (``...-manylinux_2_28_x86_64.whl`` ->
    ``linux-x64``), or None for a platform this add-on does not ship."""
    for tag in wheel.name.removesuffix(".whl").split("-")[-1].split("."):
        if tag.startswith("manylinux") and tag.endswith("x86_64"):
            return "linux-x64"
        if tag.startswith("macosx_") and tag.endswith(("_arm64", "_x86_64")):
            return "macos-arm64" if tag.endswith("_arm64") else "macos-x64"
        if tag == "win_amd64":
            return "windows-x64"
    return None


def cached_wheel(cache: Path, python: str, platform: str) -> Path | None:
    """The embreex wheel for ``python`` ("3.13") and a Blender ``platform`` in ``cache``, if any."""
    abi = "cp" + python.replace(".", "")
    pattern = f"{EMBREEX}-{EMBREEX_VERSION}-{abi}-{abi}-*.whl"
    matches = [path for path in sorted(cache.glob(pattern)) if wheel_platform(path) == platform]
    return matches[0] if matches else None


def fetch_wheels(platforms: list[str], cache: Path = WHEEL_CACHE) -> list[Path]:
    """The embreex wheels (every Python in PYTHONS) for ``platforms``, downloading missing ones
    into ``cache``; raises DownloadError when pip cannot get one."""
    cache.mkdir(parents=True, exist_ok=True)
    wheels = []
    for platform in platforms:
        for python in PYTHONS:
            wheel = cached_wheel(cache, python, platform)
            if wheel is None:
                print(
                    f"whitted: downloading {EMBREEX} {EMBREEX_VERSION} for Python {python}, "
                    f"{platform}",
                    file=sys.stderr,
                )
                pip = subprocess.run(
                    [
                        sys.executable,
                        "-m",
                        "pip",
                        "download",
                        f"{EMBREEX}=={EMBREEX_VERSION}",
                        "--no-deps",
                        "--only-binary=:all:",
                        "--python-version",
                        python,
                        "--platform",
                        PIP_PLATFORMS[platform],
                        "--dest",
                        str(cache),
                        "--disable-pip-version-check",
                        "--quiet",
                    ],
                    capture_output=True,
                    text=True,
                    check=False,
                )
                wheel = cached_wheel(cache, python, platform)
                if wheel is None:
                    detail = (pip.stderr.strip().splitlines() or ["no wheel downloaded"])[-1]
                    raise DownloadError(
                        f"cannot download the {EMBREEX} {EMBREEX_VERSION} wheel "
                        f"for Python {python}, {platform}: {detail}"
                    )
            wheels.append(wheel)
    return wheels


def staged_manifest(text: str, platforms: list[str], wheels: list[Path]) -> str:
    """The manifest ``text`` with its ``platforms`` line replaced by ``platforms`` and a
    ``wheels`` list of ``./wheels/<name>`` for each of ``wheels``."""
    if re.search(r"^wheels\s*=", text, re.MULTILINE):
        raise PackageError(f"{MANIFEST} already lists wheels; the source manifest must not")
    listed = "".join(f'  "./wheels/{wheel.name}",\n' for wheel in wheels)
    replacement = f"platforms = {json.dumps(platforms)}\nwheels = [\n{listed}]\n"
    text, count = re.subn(
        r"^platforms\s*=\s*\[[^\]]*\]\n", lambda _: replacement, text, count=1, flags=re.MULTILINE
    )
    if count != 1:
        raise PackageError(f"{MANIFEST} has no one-line 'platforms = [...]' to replace")
    tomllib.loads(text)  # still TOML
    return text


def stage(platforms: list[str], wheels: list[Path], dest: Path, output_dir: Path) -> Path:
    """A copy of the add-on in ``dest`` (without dot-files, ./wheels, ./dist, the output
    folder and any zip), its wheels in ``dest/wheels`` and its manifest listing them."""
    skip_dirs = {(ROOT / "wheels").resolve(), (ROOT / "dist").resolve(), output_dir.resolve()}

    def ignore(directory: str, names: list[str]) -> set[str]:
        here = Path(directory).resolve()
        return {
            name
            for name in names
            if name == "__pycache__"
            or name.endswith(".zip")
            or (here / name).resolve() in skip_dirs
            or (here == ROOT.resolve() and name.startswith("."))
        }

    shutil.copytree(ROOT, dest, ignore=ignore)
    (dest / "wheels").mkdir()
    for wheel in wheels:
        shutil.copy2(wheel, dest / "wheels" / wheel.name)
    manifest = dest / MANIFEST
    manifest.write_text(staged_manifest(manifest.read_text(), platforms, wheels))
    return dest


def extension_builder() -> Path:
    """blender_ext.py, Blender's extension build/validate tool, from the installed bpy."""
    spec = importlib.util.find_spec("bpy")
    for location in (spec.submodule_search_locations or []) if spec else []:
        found = sorted(Path(location).glob("*/scripts/addons_core/bl_pkg/cli/blender_ext.py"))
        if found:
            return found[-1]
    raise PackageError("blender_ext.py not found: is bpy installed in this Python?")


def build(source: Path, output_dir: Path, platforms: list[str]) -> list[Path]:
    """Runs ``blender_ext.py build --split-platforms`` on ``source``; the zips it wrote."""
    manifest = tomllib.loads((source / MANIFEST).read_text())
    output_dir.mkdir(parents=True, exist_ok=True)
    zips = [
        output_dir / f"{manifest['id']}-{manifest['version']}-{p.replace('-', '_')}.zip"
        for p in platforms
    ]
    for stale in zips:  # a zip left by an earlier run must not pass for this one
        stale.unlink(missing_ok=True)
    run = subprocess.run(
        [
            sys.executable,
            str(extension_builder()),
            "build",
            "--source-dir",
            str(source),
            "--output-dir",
            str(output_dir),
            "--split-platforms",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    if run.returncode != 0 or not all(path.is_file() for path in zips):
        raise PackageError(f"blender_ext.py build failed:\n{run.stdout}{run.stderr}".rstrip())
    return zips


def package(platforms: list[str], output_dir: Path = DIST, cache: Path = WHEEL_CACHE) -> list[Path]:
    """One zip per platform in ``output_dir`` with the embreex wheels bundled; their paths."""
    wheels = fetch_wheels(platforms, cache)
    with tempfile.TemporaryDirectory(prefix="whitted-package-") as temp:
        source = stage(platforms, wheels, Path(temp) / "whitted", output_dir)
        return build(source, output_dir, platforms)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="./whitted package",
        description="Build dist/whitted-<version>-<platform>.zip with embreex bundled as wheels "
        "(Python 3.11 for Blender 4.2-5.0 and 3.13 for Blender 5.1+).",
    )
    parser.add_argument(
        "--platform",
        choices=[*PIP_PLATFORMS, "all"],
        default="all",
        help="the platform to build for (default: all, one zip each)",
    )
    parser.add_argument(
        "-o",
        "--output-dir",
        type=Path,
        default=DIST,
        help="where to write the zips (default: dist/)",
    )
    args = parser.parse_args(argv)
    platforms = list(PIP_PLATFORMS) if args.platform == "all" else [args.platform]
    try:
        zips = package(platforms, args.output_dir.resolve())
    except PackageError as error:
        print(f"whitted: error: {error}", file=sys.stderr)
        return 1
    for path in zips:
        print(f"{path}  ({path.stat().st_size / 1e6:.1f} MB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
