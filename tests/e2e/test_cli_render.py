"""``./whitted render`` renders through the Whitted engine and Blender's image output."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from cli_support import SAMPLES, read_image, run_cli_command

WHITTED_1980 = SAMPLES / "whitted_1980.blend"
LIGHT = SAMPLES / "light_point.blend"
MAGIC = {
    ".png": b"\x89PNG",
    ".exr": b"\x76\x2f\x31\x01",
    ".jpg": b"\xff\xd8\xff",
    ".tif": b"II*\x00",
}
FAST = ("--percentage", "10", "--samples", "1")  # 32x24 pixels from the 320x240 samples


def rendered(result):
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    return result


def test_no_file_renders_the_bundled_scene_to_whitted_png(cli, tmp_path):
    result = rendered(cli(*FAST))
    assert "whitted.png" in result.stdout
    assert read_image(tmp_path / "whitted.png").shape[:2] == (24, 32)


@pytest.mark.parametrize("suffix", sorted(MAGIC))
def test_output_format_follows_the_extension(cli, tmp_path, suffix):
    rendered(cli(LIGHT, "-o", f"out{suffix}", *FAST))
    assert (tmp_path / f"out{suffix}").read_bytes().startswith(MAGIC[suffix])


def test_without_output_the_files_own_output_path_is_used(cli, tmp_path):
    blend = tmp_path / "scene.blend"
    shutil.copy(LIGHT, blend)  # its output path is //render/light_point_####
    rendered(cli(blend, "-f", "7", *FAST))
    assert (tmp_path / "render" / "light_point_0007.png").is_file()


def test_hashes_in_output_become_the_frame_number(cli, tmp_path):
    rendered(cli(LIGHT, "-f", "3", "-o", "frame_##.png", *FAST))
    assert (tmp_path / "frame_03.png").is_file()


def test_animation_renders_each_frame_of_the_range(cli, tmp_path):
    rendered(cli(LIGHT, "-s", "2", "-e", "4", "-o", "anim_#.png", *FAST))
    assert sorted(p.name for p in tmp_path.glob("anim_*.png")) == [
        f"anim_{f}.png" for f in (2, 3, 4)
    ]


def test_animation_without_hashes_appends_four_digits_before_the_extension(cli, tmp_path):
    rendered(cli(LIGHT, "-s", "1", "-e", "2", "-o", "seq.png", *FAST))
    assert sorted(p.name for p in tmp_path.glob("seq*.png")) == ["seq0001.png", "seq0002.png"]


def test_percentage_scales_the_image(cli, tmp_path):
    rendered(cli(LIGHT, "-o", "half.png", "--percentage", "20", "--samples", "1"))
    assert read_image(tmp_path / "half.png").shape[:2] == (48, 64)


def test_stats_json_reports_size_samples_rays_and_seconds(cli, tmp_path):
    rendered(
        cli(
            WHITTED_1980,
            "-o",
            "w.png",
            "--percentage",
            "10",
            "--samples",
            "2",
            "--stats",
            "stats.json",
        )
    )
    stats = json.loads((tmp_path / "stats.json").read_text())
    assert (stats["width"], stats["height"], stats["samples"]) == (32, 24, 2)
    assert set(stats["rays"]) >= {"camera", "shadow", "reflection", "refraction"}
    assert all(isinstance(n, int) and n >= 0 for n in stats["rays"].values())
    assert stats["rays"]["camera"] >= 32 * 24 * 2
    assert min(stats["rays"]["reflection"], stats["rays"]["refraction"]) > 0  # mirror, glass
    assert set(stats["seconds"]) >= {"sync", "build", "trace", "total"}
    assert all(s >= 0.0 for s in stats["seconds"].values())


def test_max_depth_zero_spawns_no_secondary_rays(cli, tmp_path):
    rendered(cli(WHITTED_1980, "-o", "w.png", *FAST, "--max-depth", "0", "--stats", "s.json"))
    rays = json.loads((tmp_path / "s.json").read_text())["rays"]
    assert rays["reflection"] == rays["refraction"] == 0


def test_animation_stats_sum_the_frames(cli, tmp_path):
    rendered(cli(LIGHT, "-s", "1", "-e", "2", "-o", "a_#.png", *FAST, "--stats", "s.json"))
    stats = json.loads((tmp_path / "s.json").read_text())
    assert [f["frame"] for f in stats["frames"]] == [1, 2]
    assert stats["rays"]["camera"] == sum(f["rays"]["camera"] for f in stats["frames"])


def test_pixel_filter_and_its_width_each_change_the_image(cli, tmp_path):
    def render(name, *options):
        rendered(cli(LIGHT, "--percentage", "10", "--samples", "4", "-o", name, *options))
        return read_image(tmp_path / name)

    narrow_box = render("box1.exr", "--filter", "box", "--filter-width", "1")
    wide_box = render("box3.exr", "--filter", "box", "--filter-width", "3")
    wide_bh = render("bh3.exr", "--filter", "blackman-harris", "--filter-width", "3")
    assert narrow_box.shape == wide_box.shape == wide_bh.shape
    assert not np.allclose(narrow_box, wide_box, atol=1e-4)
    assert not np.allclose(wide_box, wide_bh, atol=1e-4)


def test_samples_option_sets_the_samples_per_pixel(cli, tmp_path):
    rendered(cli(LIGHT, "-o", "s.png", "--percentage", "10", "--samples", "3", "--stats", "s.json"))
    assert json.loads((tmp_path / "s.json").read_text())["samples"] == 3


@pytest.mark.parametrize("enable", [False, True])
def test_scripts_in_the_blend_run_only_with_enable_autoexec(cli, tmp_path, make_blend, enable):
    blend = make_blend("scripted", marker_dir=tmp_path)
    flags = ["--enable-autoexec"] if enable else []
    rendered(cli(blend, "-o", "out.png", *flags))
    assert (tmp_path / "text_ran").exists() is enable
    assert (tmp_path / "driver_ran").exists() is enable


@pytest.mark.parametrize("blend", sorted(SAMPLES.glob("*.blend")), ids=lambda p: p.stem)
def test_every_sample_scene_renders_lit_pixels(cli, tmp_path, blend):
    rendered(cli(blend, "-o", "out.exr", *FAST))
    rgb = read_image(tmp_path / "out.exr")[..., :3]
    assert np.isfinite(rgb).all()
    assert rgb.max() > 0.05


def test_compare_prints_errors_and_times_and_writes_a_difference_image(tmp_path):
    result = rendered(
        run_cli_command(
            "compare",
            LIGHT,
            *FAST,
            "--cycles-samples",
            "4",
            "-o",
            "diff.png",
            "--stats",
            "c.json",
            cwd=tmp_path,
        )
    )
    assert "rmse" in result.stdout and "cycles" in result.stdout
    report = json.loads((tmp_path / "c.json").read_text())
    assert set(report["errors"]) == {"rmse", "mean_abs_error", "mean_rel_error", "lit_fraction"}
    assert report["cycles"]["samples"] == 4
    assert read_image(tmp_path / "diff.png").shape[:2] == (24, 32)


def test_compare_with_whitted_light_paths_sees_the_mirror_and_glass_cycles_traces(tmp_path):
    """Cycles limited to direct light renders the mirror and glass spheres black; limited to
    Whitted's paths (mirror and refraction bounces, no diffuse bounces) it agrees far better."""

    def mean_rel_error(*options: str) -> float:
        rendered(
            run_cli_command(
                "compare",
                WHITTED_1980,
                *FAST,
                "--cycles-samples",
                "16",
                *options,
                "--stats",
                "c.json",
                cwd=tmp_path,
            )
        )
        return json.loads((tmp_path / "c.json").read_text())["errors"]["mean_rel_error"]

    direct_only = mean_rel_error("--cycles-bounces", "0")
    whitted_paths = mean_rel_error("--cycles-whitted-paths")
    assert whitted_paths < 0.5 * direct_only


@pytest.mark.parametrize(
    ("options", "workers"),
    [
        (("--threads", "1"), "1 thread"),
        (("--threads", "2", "--workers", "threads"), "2 threads"),
        (("--threads", "2", "--workers", "processes"), "2 processes"),
    ],
)
def test_threads_and_workers_options_choose_what_renders(cli, tmp_path, options, workers):
    four_tiles = ("--percentage", "30", "--samples", "1")  # 96x72 pixels, 64 px tiles
    result = rendered(cli(LIGHT, "-o", "out.png", *four_tiles, *options, "--stats", "stats.json"))
    assert json.loads((tmp_path / "stats.json").read_text())["workers"] == workers
    assert f", {workers})" in result.stdout
