"""Command line: ``./whitted render|compare [FILE.blend] [options]`` through real Blender (bpy).

Run as a script (``python -P engine/cli.py render ...``); it imports the repository as the
add-on package ``whitted``, registers it, opens the .blend with scripts disabled (unless
``--enable-autoexec``), applies the options and renders with Blender's own image output
(``compare`` also renders with Cycles and prints the errors between the two).
Every failure the user can cause ends in one ``whitted: error: ...`` line and exit status 1
(2 for a bad command line).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys
import tempfile
import time
import traceback
from pathlib import Path
from types import ModuleType
from typing import Any, Self

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
ADDON_NAME = "whitted"
DEFAULT_SCENE = ROOT / "sample_blends" / "whitted_1980.blend"
DEFAULT_OUTPUT = "whitted.png"
BLEND_MAGIC = (b"BLENDER", b"\x1f\x8b", b"\x28\xb5\x2f\xfd")  # plain, gzip, zstd
FORMATS = {
    ".png": "PNG",
    ".exr": "OPEN_EXR",
    ".jpg": "JPEG",
    ".jpeg": "JPEG",
    ".tif": "TIFF",
    ".tiff": "TIFF",
    ".bmp": "BMP",
    ".tga": "TARGA",
    ".hdr": "HDR",
    ".webp": "WEBP",
}
FILTERS = {"box": "BOX", "blackman-harris": "BLACKMAN_HARRIS"}
WORKERS = {"auto": "AUTO", "threads": "THREADS", "processes": "PROCESSES"}
CHOICES = {"filter": FILTERS, "workers": WORKERS}  # option -> its values' property items
# option name -> (settings owner under the scene, property)
SETTINGS = {
    "samples": ("whitted", "samples"),
    "max_depth": ("whitted", "max_depth"),
    "filter": ("whitted", "pixel_filter"),
    "filter_width": ("whitted", "filter_width"),
    "percentage": ("render", "resolution_percentage"),
    "threads": ("whitted", "threads"),
    "workers": ("whitted", "workers"),
}


class CliError(Exception):
    """A failure the user caused or can fix; reported as one line."""

    def __init__(self, message: str, status: int = 1) -> None:
        super().__init__(message)
        self.status = status


class _Parser(argparse.ArgumentParser):
    """argparse that raises CliError instead of printing usage and exiting."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise CliError(message, status=2)


def _scene_options(parser: argparse.ArgumentParser) -> None:
    """Options shared by ``render`` and ``compare``: the scene, its frame and quality."""
    parser.add_argument(
        "file", nargs="?", type=Path, help=f"scene to render (default: {DEFAULT_SCENE.name})"
    )
    parser.add_argument("--samples", type=int, help="anti-aliasing samples per pixel")
    parser.add_argument("--max-depth", type=int, help="maximum reflection/refraction depth")
    parser.add_argument("--filter", choices=sorted(FILTERS), help="pixel filter")
    parser.add_argument("--filter-width", type=float, help="pixel filter width in pixels")
    parser.add_argument("--percentage", type=int, help="resolution percentage")
    parser.add_argument("--threads", type=int, help="workers (0 = one per core, the default)")
    parser.add_argument(
        "--workers", choices=list(WORKERS), help="threads, processes, or by render size (auto)"
    )
    parser.add_argument("--stats", type=Path, help="write statistics to this JSON file")
    parser.add_argument(
        "--enable-autoexec", action="store_true", help="allow Python scripts stored in the .blend"
    )


def build_parser() -> argparse.ArgumentParser:
    """The ``whitted`` command line."""
    parser = _Parser(prog="whitted", description="Whitted ray tracer for Blender scenes.")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    render = commands.add_parser("render", help="render a .blend with the Whitted engine")
    _scene_options(render)
    render.add_argument(
        "-o", "--output", help="image path; its extension picks the format, '#' = frame digits"
    )
    frames = render.add_mutually_exclusive_group()
    frames.add_argument("-f", "--frame", type=int, help="render this one frame")
    frames.add_argument("-s", "--start", type=int, help="render an animation from this frame")
    render.add_argument("-e", "--end", type=int, help="last frame of the animation")
    compare = commands.add_parser("compare", help="render with Whitted and Cycles, print errors")
    _scene_options(compare)
    compare.add_argument("-o", "--output", help="write the absolute difference image here")
    compare.add_argument("-f", "--frame", type=int, help="frame to compare")
    compare.add_argument("--cycles-samples", type=int, help="Cycles samples per pixel")
    paths = compare.add_mutually_exclusive_group()
    paths.add_argument("--cycles-bounces", type=int, help="Cycles bounces (0 = direct light)")
    paths.add_argument(
        "--cycles-whitted-paths",
        action="store_true",
        help="limit Cycles to the light paths a Whitted tracer follows: direct light, mirror "
        "and refraction bounces up to Whitted's max depth, no diffuse bounces, no caustics",
    )
    compare.set_defaults(start=None, end=None)
    return parser


def load_addon() -> ModuleType:
    """Import the repository as the add-on package ``whitted`` and register it (once)."""
    if ADDON_NAME in sys.modules:
        return sys.modules[ADDON_NAME]
    spec = importlib.util.spec_from_file_location(
        ADDON_NAME, ROOT / "__init__.py", submodule_search_locations=[str(ROOT)]
    )
    if spec is None or spec.loader is None:
        raise CliError(f"cannot load the add-on from {ROOT}")
    addon = importlib.util.module_from_spec(spec)
    sys.modules[ADDON_NAME] = addon
    spec.loader.exec_module(addon)
    addon.register()
    return addon


def check_blend(path: Path) -> Path:
    """The absolute path of an existing .blend file, or a CliError saying what is wrong."""
    if not path.exists():
        raise CliError(f"no such file: {path}")
    if not path.is_file():
        raise CliError(f"not a file: {path}")
    with path.open("rb") as stream:
        if not stream.read(7).startswith(BLEND_MAGIC):
            raise CliError(f"not a .blend file: {path}")
    return path.resolve()


def output_format(output: str) -> str | None:
    """Blender's file format for an output path's extension; None keeps the file's format."""
    suffix = Path(output.replace("#", "0")).suffix.lower()
    if not suffix:
        return None
    if suffix not in FORMATS:
        known = ", ".join(sorted(FORMATS))
        raise CliError(f"unknown image extension '{suffix}' (known: {known})")
    return FORMATS[suffix]


def animation_path(output: str) -> str:
    """Output pattern for frames: '#' marks the digits; without it '####' precedes the extension."""
    if "#" in output:
        return output
    path = Path(output)
    return str(path.with_name(f"{path.stem}####{path.suffix}"))


def set_setting(owner: Any, prop: str, value: Any, option: str) -> None:
    """Set ``owner.prop``, rejecting values outside the property's range as a CliError."""
    rna = owner.bl_rna.properties.get(prop)
    if rna is None:
        raise CliError(f"--{option} is not supported by this version of the engine")
    if rna.type in {"INT", "FLOAT"} and not rna.hard_min <= value <= rna.hard_max:
        low, high = f"{rna.hard_min:g}", f"{rna.hard_max:g}"
        raise CliError(f"--{option} must be between {low} and {high}, got {value:g}")
    setattr(owner, prop, value)


def apply_options(scene: Any, args: argparse.Namespace) -> None:
    """Apply the quality, resolution and frame options to the scene."""
    for name, (owner_name, prop) in SETTINGS.items():
        value = getattr(args, name)
        if value is not None:
            value = CHOICES[name][value] if name in CHOICES else value
            set_setting(getattr(scene, owner_name), prop, value, name.replace("_", "-"))
    if args.frame is not None:
        set_setting(scene, "frame_current", args.frame, "frame")
    start = scene.frame_start if args.start is None else args.start
    end = scene.frame_end if args.end is None else args.end
    if start > end:
        raise CliError(f"start frame {start} is after end frame {end}")
    # Blender moves the other end of the range along, so widen the range before narrowing it.
    order = (
        [("end", end), ("start", start)]
        if start > scene.frame_end
        else [("start", start), ("end", end)]
    )
    for name, frame in order:
        set_setting(scene, f"frame_{name}", frame, name)


def blender_error(error: RuntimeError) -> str:
    """The message of an operator's RuntimeError without Blender's 'Error: ' prefix."""
    return str(error).strip().splitlines()[-1].removeprefix("Error: ")


def open_scene(bpy: Any, blend: Path, enable_autoexec: bool) -> Any:
    """Open the .blend (scripts disabled unless asked) and return its scene set up for Whitted."""
    bpy.context.preferences.filepaths.use_scripts_auto_execute = enable_autoexec
    try:
        bpy.ops.wm.open_mainfile(filepath=str(blend), load_ui=False)
    except RuntimeError as error:
        raise CliError(blender_error(error)) from None
    scene = bpy.context.scene
    scene.render.engine = "WHITTED"
    if scene.camera is None:
        raise CliError(f"scene '{scene.name}' in {blend.name} has no camera")
    return scene


class StatsRecorder:
    """Collects the engine's statistics after each rendered frame (Blender render handlers)."""

    def __init__(self, bpy: Any, last_stats: dict[str, Any]) -> None:
        self.handlers = bpy.app.handlers
        self.last_stats = last_stats
        self.frames: list[dict[str, Any]] = []

    def __enter__(self) -> Self:
        self.handlers.render_pre.append(self.clear)
        self.handlers.render_post.append(self.record)
        return self

    def __exit__(self, *_: object) -> None:
        self.handlers.render_pre.remove(self.clear)
        self.handlers.render_post.remove(self.record)

    def clear(self, *_: Any) -> None:
        self.last_stats.clear()

    def record(self, scene: Any, *_: Any) -> None:
        if self.last_stats:
            self.frames.append({**self.last_stats, "frame": scene.frame_current})

    def summary(self) -> dict[str, Any]:
        """The last frame's statistics; for an animation, ray counts and seconds summed too."""
        if not self.frames:
            raise CliError("the Whitted engine finished without rendering")
        result = dict(self.frames[-1])
        if len(self.frames) > 1:
            for key in ("rays", "seconds"):
                names = {k: None for f in self.frames for k in f[key]}
                result[key] = {k: sum(f[key].get(k, 0) for f in self.frames) for k in names}
            result["frames"] = self.frames
        return result


def prepare(args: argparse.Namespace) -> tuple[Any, ModuleType, Any]:
    """Check the input, register the add-on, open the scene and apply the options."""
    if args.frame is not None and args.end is not None:
        raise CliError("-f/--frame cannot be combined with -s/--start or -e/--end", status=2)
    blend = check_blend(args.file or DEFAULT_SCENE)
    import bpy  # here, after the argument checks: importing Blender takes a second

    addon = load_addon()
    scene = open_scene(bpy, blend, args.enable_autoexec)
    apply_options(scene, args)
    return bpy, addon, scene


def run_render(bpy: Any, **options: bool) -> float:
    """``bpy.ops.render.render(**options)``; returns wall seconds, Blender's errors as CliError."""
    started = time.perf_counter()
    try:
        bpy.ops.render.render(**options)
    except RuntimeError as error:
        raise CliError(blender_error(error)) from None
    return time.perf_counter() - started


def write_json(path: Path | None, data: dict[str, Any]) -> None:
    """Write ``data`` as JSON to ``path`` (creating its folder, as Blender does for images)."""
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(data, indent=2) + "\n")


def render(args: argparse.Namespace) -> str:
    """``whitted render``: render as the arguments say; returns a one-line summary."""
    output = args.output if args.output or args.file else DEFAULT_OUTPUT
    image_format = output_format(output) if output else None
    animation = args.start is not None or args.end is not None
    bpy, addon, scene = prepare(args)
    if image_format:
        scene.render.image_settings.file_format = image_format
    if output:
        absolute = output if output.startswith("//") else str(Path(output).absolute())
        scene.render.filepath = animation_path(absolute) if animation else absolute
    if not animation and (not output or "#" in output):
        scene.render.filepath = scene.render.frame_path(frame=scene.frame_current)
    with StatsRecorder(bpy, addon.engine.render_engine.LAST_STATS) as recorder:
        seconds = run_render(bpy, write_still=not animation, animation=animation)
    stats = recorder.summary()
    write_json(args.stats, stats)
    if animation:
        first = scene.render.frame_path(frame=scene.frame_start)
        last = scene.render.frame_path(frame=scene.frame_end)
        written = f"{len(recorder.frames)} frames {first} .. {last}"
    else:
        written = scene.render.filepath
    size = f"{stats['width']}x{stats['height']}"
    return f"whitted: wrote {written} ({size}, {seconds:.2f} s, {stats['workers']})"


def render_pixels(bpy: Any, scene: Any, engine: str, path: Path) -> tuple[np.ndarray, float]:
    """Render the current frame with ``engine`` to a float EXR; its pixels and wall seconds."""
    scene.render.engine = engine
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.filepath = str(path)
    seconds = run_render(bpy, write_still=True)
    image = bpy.data.images.load(str(path))
    pixels = np.empty(image.size[0] * image.size[1] * image.channels, np.float32)
    image.pixels.foreach_get(pixels)
    pixels = pixels.reshape(image.size[1], image.size[0], image.channels)
    bpy.data.images.remove(image)
    return pixels, seconds


def save_pixels(bpy: Any, pixels: np.ndarray, path: str) -> None:
    """Write an RGBA float image in the format its extension names."""
    height, width = pixels.shape[:2]
    image = bpy.data.images.new("whitted_difference", width, height, float_buffer=True)
    image.pixels.foreach_set(pixels.ravel())
    image.filepath_raw = str(Path(path).absolute())
    image.file_format = output_format(path) or "PNG"
    image.save()
    bpy.data.images.remove(image)


def whitted_light_paths(scene) -> None:
    """Cycles settings that follow only the paths Whitted traces, for a like-for-like error."""
    depth = int(scene.whitted.max_depth)
    cycles = scene.cycles
    cycles.max_bounces = depth
    cycles.diffuse_bounces = 0
    cycles.glossy_bounces = depth
    cycles.transmission_bounces = depth
    cycles.transparent_max_bounces = depth
    cycles.volume_bounces = 0
    cycles.caustics_reflective = False
    cycles.caustics_refractive = False


def compare(args: argparse.Namespace) -> str:
    """``whitted compare``: the same frame with Whitted and Cycles, errors and times."""
    if args.output:
        output_format(args.output)
    bpy, addon, scene = prepare(args)
    if args.cycles_samples is not None:
        set_setting(scene.cycles, "samples", args.cycles_samples, "cycles-samples")
    if args.cycles_bounces is not None:
        set_setting(scene.cycles, "max_bounces", args.cycles_bounces, "cycles-bounces")
    if args.cycles_whitted_paths:
        whitted_light_paths(scene)
    scene.cycles.device = "CPU"
    compare_module = importlib.import_module(f"{ADDON_NAME}.engine.compare")
    with tempfile.TemporaryDirectory() as tmp:
        with StatsRecorder(bpy, addon.engine.render_engine.LAST_STATS) as recorder:
            whitted, whitted_s = render_pixels(bpy, scene, "WHITTED", Path(tmp, "whitted.exr"))
        cycles, cycles_s = render_pixels(bpy, scene, "CYCLES", Path(tmp, "cycles.exr"))
    errors = compare_module.image_errors(whitted, cycles)
    if args.output:
        save_pixels(bpy, compare_module.difference_image(whitted, cycles), args.output)
    report = {
        "whitted": recorder.summary(),
        "cycles": {"samples": scene.cycles.samples, "seconds": cycles_s},
        "whitted_seconds": whitted_s,
        "errors": errors,
    }
    write_json(args.stats, report)
    return (
        f"whitted {whitted_s:.2f} s, cycles {cycles_s:.2f} s ({scene.cycles.samples} samples): "
        f"rmse {errors['rmse']:.4g}, mean abs {errors['mean_abs_error']:.4g}, "
        f"mean rel {100 * errors['mean_rel_error']:.2f}% over "
        f"{100 * errors['lit_fraction']:.0f}% lit pixels"
    )


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit status."""
    try:
        args = build_parser().parse_args(argv)
        print({"render": render, "compare": compare}[args.command](args))
    except CliError as error:
        print(f"whitted: error: {error}", file=sys.stderr)
        return error.status
    except Exception as error:  # noqa: BLE001  (no traceback for users; name the failure)
        print(f"whitted: error: {type(error).__name__}: {error}".splitlines()[0], file=sys.stderr)
        if os.environ.get("WHITTED_DEBUG"):
            traceback.print_exc()
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
