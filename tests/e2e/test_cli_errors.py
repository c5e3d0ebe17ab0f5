"""Bad input to ``./whitted render`` ends in one error line and a non-zero exit, no traceback."""

from __future__ import annotations

import pytest
from cli_support import SAMPLES, error_lines

LIGHT = SAMPLES / "light_point.blend"


def assert_one_line_error(result, status: int, words: str) -> None:
    assert result.returncode == status, result.stderr
    lines = error_lines(result)
    assert len(lines) == 1, result.stderr
    assert words in lines[0]
    assert "Traceback" not in result.stderr + result.stdout


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--no-such-option"], "unrecognized arguments: --no-such-option"),
        (["--samples", "many"], "invalid int value"),
        (["--filter", "gaussian"], "invalid choice"),
        (["-f", "1", "-s", "2"], "not allowed with"),
        (["-f", "1", "-e", "2"], "cannot be combined"),
        (["a.blend", "b.blend"], "unrecognized arguments"),
    ],
)
def test_bad_command_line_exits_with_usage_status(cli, args, words):
    assert_one_line_error(cli(*args), 2, words)


def test_missing_file_is_named(cli):
    assert_one_line_error(cli("missing.blend"), 1, "no such file: missing.blend")


def test_directory_is_not_a_file(cli, tmp_path):
    assert_one_line_error(cli(tmp_path), 1, "not a file")


def test_text_file_is_not_a_blend(cli, tmp_path):
    fake = tmp_path / "fake.blend"
    fake.write_text("hello\n")
    assert_one_line_error(cli(fake), 1, "not a .blend file")


def test_truncated_blend_reports_blenders_reason(cli, tmp_path):
    broken = tmp_path / "broken.blend"
    broken.write_bytes(b"BLENDER-v405REND" + bytes(16))
    result = cli(broken)
    assert_one_line_error(result, 1, "broken.blend")


def test_unknown_output_extension(cli):
    assert_one_line_error(cli(LIGHT, "-o", "out.xyz"), 1, "unknown image extension '.xyz'")


def test_scene_without_camera(cli, make_blend):
    assert_one_line_error(cli(make_blend("no_camera")), 1, "has no camera")


def test_engine_errors_reach_the_user_as_one_line(cli, make_blend, tmp_path):
    result = cli(make_blend("clipped"), "-o", "out.png")
    assert_one_line_error(result, 1, "camera clip end 1.0 must exceed clip start 10.0")
    assert not (tmp_path / "out.png").exists()


@pytest.mark.parametrize(
    ("option", "value"),
    [
        ("--samples", "0"),
        ("--max-depth", "-1"),
        ("--filter-width", "0"),
        ("--percentage", "0"),
        ("--threads", "-1"),
    ],
)
def test_out_of_range_values_name_the_option_and_range(cli, option, value):
    assert_one_line_error(
        cli(LIGHT, "-o", "out.png", option, value), 1, f"{option} must be between"
    )


def test_start_after_end(cli):
    assert_one_line_error(
        cli(LIGHT, "-o", "out.png", "-s", "5", "-e", "2"), 1, "start frame 5 is after end frame 2"
    )
