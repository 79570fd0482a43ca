"""Every command that writes files: a failed command leaves no output (no file, no folder,
nothing changed), and a successful one writes through the atomic write's rule."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import numpy as np
import pytest

from test_cli import assert_one_line_error, run_main

SIZE = "16x12"


def snapshot(folder: Path) -> dict:
    """Every path under ``folder`` with its kind and content, to compare before and after."""
    state = {}
    for path in sorted(folder.rglob("*")):
        key = str(path.relative_to(folder))
        if path.is_symlink():
            state[key] = ("link", os.readlink(path))
        elif path.is_dir():
            state[key] = ("dir",)
        else:
            state[key] = ("file", path.read_bytes(), stat.S_IMODE(path.stat().st_mode))
    return state


def fails_leaving_nothing(tmp_path: Path, *argv: str) -> str:
    """Run the command, expect a one-line error, and check ``tmp_path`` is as before."""
    before = snapshot(tmp_path)
    status, _, stderr = run_main(*argv)
    line = assert_one_line_error(status, stderr)
    assert snapshot(tmp_path) == before, line
    return line


# --------------------------------------------------------------------------- render


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--method", "nope"], "unknown method"),
        (["--n", "0"], "outside"),
        (["--size", "0x10"], "width"),
        (["--size", "1x"], "WxH"),
        (["--scene", "no-such-scene"], "no-such-scene"),
        (["--option", "k=3"], "k"),
        (["--method", "lut", "--n", "300"], "lut"),
        (["--method", "lut", "--option", "samples=1"], "samples"),
    ],
)
def test_render_fails_leaving_no_file_and_no_folder(tmp_path, args, needle):
    base = {"--scene": "sphere", "--size": SIZE, "--out": str(tmp_path / "new" / "sub" / "x.png")}
    base.update(zip(args[::2], args[1::2]))
    argv = ["render"] + [item for pair in base.items() for item in pair]
    assert needle in fails_leaving_nothing(tmp_path, *argv)


@pytest.mark.parametrize(
    "args",
    [
        ["--option", "squarings=-1"],
        ["--size", "0x10"],
        ["--method", "lut", "--option", "samples=1"],
    ],
)
def test_render_checks_every_argument_before_loading_the_scene(tmp_path, monkeypatch, args):
    import specshade.render.frame as frame

    def load_scene(*_, **__):
        raise AssertionError("the scene was loaded before the arguments were checked")

    monkeypatch.setattr(frame, "load_scene", load_scene)
    line = fails_leaving_nothing(
        tmp_path, "render", "--scene", "torus", *args, "--out", str(tmp_path / "x.png")
    )
    assert "scene was loaded" not in line


def test_render_refuses_a_path_under_a_file(tmp_path):
    (tmp_path / "file").write_text("x")
    line = fails_leaving_nothing(
        tmp_path,
        "render",
        "--scene",
        "sphere",
        "--size",
        SIZE,
        "--out",
        str(tmp_path / "file" / "x.png"),
    )
    assert "file" in line


def test_render_to_dev_null_works_and_dev_null_stays_a_device():
    status, stdout, stderr = run_main(
        "render", "--scene", "sphere", "--size", SIZE, "--out", "/dev/null"
    )
    assert status == 0, stderr
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_render_to_dev_full_says_no_space_and_leaves_the_device():
    status, _, stderr = run_main(
        "render", "--scene", "sphere", "--size", SIZE, "--out", "/dev/full"
    )
    line = assert_one_line_error(status, stderr, 1)
    assert "No space left on device" in line and "/dev/full" in line
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


def test_render_through_a_symlink_replaces_the_file_it_points_at(tmp_path):
    real = tmp_path / "real.png"
    real.write_bytes(b"old")
    link = tmp_path / "link.png"
    link.symlink_to(real)
    status, _, stderr = run_main("render", "--scene", "sphere", "--size", SIZE, "--out", link)
    assert status == 0, stderr
    assert link.is_symlink() and real.read_bytes().startswith(b"\x89PNG")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.png", "real.png"]


# --------------------------------------------------------------------------- compare


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--size", "1x1"], "width"),
        (["--size", "3x3"], "width"),
        (["--methods", "exact,nope"], "unknown method"),
        (["--n", "2000"], "outside"),
        (["--methods", "all", "--n", "300"], "lut"),
        (["--scene", "no-such-scene"], "no-such-scene"),
    ],
)
def test_compare_fails_leaving_no_folder(tmp_path, args, needle):
    base = {
        "--scene": "sphere",
        "--methods": "exact",
        "--size": SIZE,
        "--out": str(tmp_path / "new" / "c"),
    }
    base.update(zip(args[::2], args[1::2]))
    argv = ["compare"] + [item for pair in base.items() for item in pair]
    assert needle in fails_leaving_nothing(tmp_path, *argv)


def test_compare_with_a_file_in_the_way_changes_no_file(tmp_path):
    out = tmp_path / "c"
    out.mkdir()
    (out / "metrics.json").write_text("old metrics")
    (out / "contact_sheet.png").mkdir()  # a folder in the way of the sheet
    line = fails_leaving_nothing(
        tmp_path,
        "compare",
        "--scene",
        "sphere",
        "--methods",
        "exact",
        "--size",
        SIZE,
        "--out",
        str(out),
    )
    assert "contact_sheet.png" in line and ".tmp" not in line


# --------------------------------------------------------------------------- glsl


def test_glsl_lut_with_its_table_path_blocked_writes_no_code(tmp_path):
    (tmp_path / "x.spec_lobe_table.npy").mkdir()
    line = fails_leaving_nothing(
        tmp_path, "glsl", "--method", "lut", "--n", "64", "--out", str(tmp_path / "x.glsl")
    )
    assert "x.spec_lobe_table.npy" in line


def test_glsl_lut_with_its_table_path_blocked_keeps_the_old_code(tmp_path):
    (tmp_path / "x.glsl").write_text("// old code")
    (tmp_path / "x.spec_lobe_table.npy").mkdir()
    fails_leaving_nothing(
        tmp_path, "glsl", "--method", "lut", "--n", "64", "--out", str(tmp_path / "x.glsl")
    )


@pytest.mark.parametrize(
    "args",
    [
        ["--method", "nope", "--n", "8"],
        ["--method", "lut", "--n", "300"],
        ["--method", "lut", "--n", "8", "--option", "samples=1"],
        ["--method", "schlick", "--n", "8", "--uniform"],
        ["--method", "lyon", "--n", "8", "--option", "q=1"],
    ],
)
def test_glsl_fails_leaving_no_file_and_no_folder(tmp_path, args):
    fails_leaving_nothing(tmp_path, "glsl", *args, "--out", str(tmp_path / "new" / "x.glsl"))


def test_glsl_lut_writes_code_and_table_into_a_new_folder(tmp_path):
    from specshade.glsl import export_lobe

    out = tmp_path / "new" / "lut.glsl"
    status, stdout, stderr = run_main("glsl", "--method", "lut", "--n", "64", "--out", out)
    assert status == 0, stderr
    lobe = export_lobe("lut", 64)
    assert out.read_text() == lobe.code
    for sampler, table in lobe.textures.items():
        np.testing.assert_array_equal(np.load(out.parent / f"lut.{sampler}.npy"), table)
    assert sorted(p.name for p in out.parent.iterdir()) == [
        "lut.glsl",
        *sorted(f"lut.{sampler}.npy" for sampler in lobe.textures),
    ]


# --------------------------------------------------------------------------- tables, report


def test_tables_fail_leaving_no_file_and_no_folder(tmp_path):
    fails_leaving_nothing(
        tmp_path, "tables", "--n-max", "0", "--out", str(tmp_path / "new" / "t.json")
    )
    (tmp_path / "file").write_text("x")
    fails_leaving_nothing(
        tmp_path, "tables", "--n-max", "2", "--out", str(tmp_path / "file" / "t.json")
    )
    (tmp_path / "folder").mkdir()
    fails_leaving_nothing(tmp_path, "tables", "--n-max", "2", "--out", str(tmp_path / "folder"))


def test_tables_write_a_new_file_in_a_new_folder(tmp_path):
    out = tmp_path / "new" / "t.json"
    status, _, stderr = run_main("tables", "--n-max", "2", "--out", out)
    assert status == 0, stderr
    assert json.loads(out.read_text())["n"] == [1, 2]
    assert sorted(p.name for p in out.parent.iterdir()) == ["t.json"]


@pytest.mark.parametrize("where", ["a file", "under a file"])
def test_report_fails_leaving_nothing(tmp_path, where):
    (tmp_path / "file").write_text("x")
    out = tmp_path / "file" if where == "a file" else tmp_path / "file" / "report"
    fails_leaving_nothing(tmp_path, "report", "--no-bench", "--no-renders", "--out", str(out))
