"""The one atomic write (:mod:`specshade._files`): modes under the umask, unique temporary
files, no half-written file on failure, and the rule for links, devices, FIFOs and folders."""

from __future__ import annotations

import errno
import json
import os
import socket
import stat
import threading
import types
from pathlib import Path

import numpy as np
import pytest

from specshade._files import (
    check_writable,
    write_atomically,
    write_bytes,
    write_json,
    write_text,
    write_together,
)
from specshade._json import jsonable

UMASKS = (0o022, 0o077, 0o002)


@pytest.fixture(params=UMASKS, ids=[f"umask{u:03o}" for u in UMASKS])
def umask(request):
    """Run the test under each umask, restoring the caller's after."""
    old = os.umask(request.param)
    try:
        yield request.param
    finally:
        os.umask(old)


def file_mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def leftovers(folder: Path) -> list[str]:
    """Temporary files the writer would have left in ``folder``."""
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


class Boom(Exception):
    pass


def failing_write(file):
    file.write(b"half of the new content")
    raise Boom("the writer failed")


# --------------------------------------------------------------------------- modes


def test_a_new_file_gets_the_mode_open_gives(tmp_path, umask):
    expected = tmp_path / "by-open.txt"
    with open(expected, "w") as handle:
        handle.write("x")
    path = write_text(tmp_path / "written.txt", "x")
    assert file_mode(path) == 0o666 & ~umask == file_mode(expected)


@pytest.mark.parametrize("old_mode", [0o600, 0o777, 0o444])
def test_a_replaced_file_gets_the_umask_mode_not_its_old_one(tmp_path, umask, old_mode):
    path = tmp_path / "old.json"
    path.write_text("old")
    os.chmod(path, old_mode)
    write_json(path, {"new": True})
    assert file_mode(path) == 0o666 & ~umask
    assert json.loads(path.read_text()) == {"new": True}


def test_created_folders_follow_the_umask(tmp_path, umask):
    path = write_bytes(tmp_path / "a" / "b" / "c.bin", b"\0")
    for folder in (tmp_path / "a", tmp_path / "a" / "b"):
        assert file_mode(folder) == 0o777 & ~umask
    assert path.read_bytes() == b"\0"


# --------------------------------------------------------------------------- atomicity


def test_the_file_and_its_folder_reach_the_disk_before_and_after_the_rename(tmp_path, monkeypatch):
    synced, renamed = [], []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(handle):
        synced.append(os.readlink(f"/proc/self/fd/{handle}"))
        real_fsync(handle)

    def replace(source, target):
        renamed.append(len(synced))
        real_replace(source, target)

    monkeypatch.setattr(os, "fsync", fsync)
    monkeypatch.setattr(os, "replace", replace)
    path = write_text(tmp_path / "f.txt", "data")
    assert renamed == [1]  # the temporary file was flushed before it was renamed
    assert Path(synced[0]).parent == tmp_path and Path(synced[0]).name.startswith(".f.txt.")
    assert synced[1:] == [str(tmp_path)]
    assert path.read_text() == "data" and leftovers(tmp_path) == []


def test_a_failing_writer_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "keep.txt"
    path.write_text("old content")
    with pytest.raises(Boom):
        write_atomically(path, failing_write)
    assert path.read_text() == "old content"
    assert leftovers(tmp_path) == []


def test_a_failing_writer_leaves_no_file_and_no_new_folder(tmp_path):
    with pytest.raises(Boom):
        write_atomically(tmp_path / "new" / "deeper" / "x.png", failing_write)
    assert list(tmp_path.iterdir()) == []


def test_a_failing_rename_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    path = tmp_path / "keep.txt"
    path.write_text("old content")

    def replace(source, target):
        raise OSError(errno.EIO, "Input/output error", source)

    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(OSError) as caught:
        write_text(path, "new content")
    assert caught.value.filename == str(path)  # the target, not the temporary file
    assert path.read_text() == "old content" and leftovers(tmp_path) == []


def test_an_os_error_of_the_writer_names_the_target(tmp_path):
    def out_of_space(file):
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(OSError) as caught:
        write_atomically(tmp_path / "f.bin", out_of_space)
    assert caught.value.errno == errno.ENOSPC and caught.value.filename == str(tmp_path / "f.bin")
    assert leftovers(tmp_path) == [] and not (tmp_path / "f.bin").exists()


def test_concurrent_writers_of_one_path_all_succeed(tmp_path):
    path = tmp_path / "shared.bin"
    contents = [bytes([i]) * 200_000 for i in range(8)]
    errors = []
    barrier = threading.Barrier(len(contents))

    def writer(data):
        barrier.wait()
        try:
            for _ in range(5):
                write_bytes(path, data)
        except Exception as error:  # noqa: BLE001 - collected for the assertion
            errors.append(error)

    threads = [threading.Thread(target=writer, args=(data,)) for data in contents]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == []
    assert path.read_bytes() in contents  # one writer's whole file, never a mix
    assert leftovers(tmp_path) == []


def test_write_together_changes_nothing_when_one_write_fails(tmp_path):
    first, second = tmp_path / "code.glsl", tmp_path / "table.npy"
    first.write_text("old code")
    with pytest.raises(Boom):
        write_together([(first, lambda file: file.write(b"new code")), (second, failing_write)])
    assert first.read_text() == "old code" and not second.exists()
    assert leftovers(tmp_path) == []


def test_write_together_refuses_before_writing_anything(tmp_path):
    first = tmp_path / "code.glsl"
    (tmp_path / "table.npy").mkdir()
    with pytest.raises(IsADirectoryError):
        write_together(
            [
                (first, lambda file: file.write(b"code")),
                (tmp_path / "table.npy", lambda file: file.write(b"table")),
            ]
        )
    assert not first.exists() and leftovers(tmp_path) == []


# --------------------------------------------------------------------------- what the path names


def test_a_directory_in_the_way_is_refused_by_its_name(tmp_path):
    folder = tmp_path / "contact_sheet.png"
    (folder / "inside").mkdir(parents=True)
    with pytest.raises(IsADirectoryError) as caught:
        write_bytes(folder, b"png")
    assert caught.value.filename == str(folder)
    assert ".tmp" not in str(caught.value)
    assert folder.is_dir() and [p.name for p in folder.iterdir()] == ["inside"]
    assert leftovers(tmp_path) == []


def test_a_file_in_the_way_of_the_folder_is_refused_by_the_targets_name(tmp_path):
    (tmp_path / "report").write_text("a file")
    target = tmp_path / "report" / "sub" / "index.html"
    with pytest.raises(NotADirectoryError) as caught:
        write_text(target, "<html>")
    assert caught.value.filename == str(target)
    assert (tmp_path / "report").read_text() == "a file"


def test_a_symlink_is_followed_and_stays_a_link(tmp_path, umask):
    real = tmp_path / "real" / "data.json"
    real.parent.mkdir()
    real.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(real)
    chain = tmp_path / "chain.json"
    chain.symlink_to(link)
    write_json(chain, [1, 2])
    assert chain.is_symlink() and link.is_symlink()
    assert json.loads(real.read_text()) == [1, 2]
    assert file_mode(real) == 0o666 & ~umask
    assert leftovers(tmp_path) == [] and leftovers(real.parent) == []


def test_a_dangling_symlink_creates_the_file_it_names(tmp_path):
    link = tmp_path / "link.txt"
    link.symlink_to(tmp_path / "missing" / "target.txt")
    write_text(link, "made")
    assert link.is_symlink() and (tmp_path / "missing" / "target.txt").read_text() == "made"


def test_a_symlink_loop_is_refused_by_its_name(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.symlink_to(b)
    b.symlink_to(a)
    with pytest.raises(OSError) as caught:
        write_text(a, "x")
    assert caught.value.errno == errno.ELOOP and caught.value.filename == str(a)
    assert a.is_symlink() and b.is_symlink()


def test_dev_null_is_written_through():
    assert write_text("/dev/null", "discarded") == Path("/dev/null")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_dev_full_fails_with_no_space_and_stays_a_device():
    with pytest.raises(OSError) as caught:
        write_bytes("/dev/full", b"x" * 100_000)
    assert caught.value.errno == errno.ENOSPC
    assert caught.value.filename == "/dev/full"
    assert "No space left on device" in str(caught.value)
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)
    assert leftovers(Path("/dev")) == sorted(
        p.name for p in Path("/dev").iterdir() if p.name.startswith(".")
    )


def test_a_fifo_is_written_through_to_its_reader(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    received = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_bytes()))
    reader.start()
    write_json(fifo, {"k": np.float32(0.5)})
    reader.join(timeout=30)
    assert json.loads(received[0]) == {"k": 0.5}
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe"]


def test_dev_stdout_writes_into_the_pipe_it_names():
    import subprocess
    import sys

    code = "from specshade._files import write_text; write_text('/dev/stdout', 'through')"
    result = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout == "through"


def test_a_symlink_to_a_device_writes_through(tmp_path):
    link = tmp_path / "out.png"
    link.symlink_to("/dev/null")
    write_bytes(link, b"png")
    assert link.is_symlink() and stat.S_ISCHR(os.stat("/dev/null").st_mode)


@pytest.mark.skipif(os.geteuid() != 0, reason="making a block device needs root")
def test_a_block_device_is_refused_by_its_name(tmp_path):
    device = tmp_path / "disk"
    os.mknod(device, stat.S_IFBLK | 0o600, os.makedev(7, 200))
    with pytest.raises(OSError) as caught:
        write_bytes(device, b"x")
    assert caught.value.filename == str(device) and "block device" in str(caught.value)
    assert stat.S_ISBLK(os.lstat(device).st_mode)
    with pytest.raises(OSError, match="block device"):
        check_writable(device)


def test_a_socket_is_refused_by_its_name(tmp_path):
    path = tmp_path / "sock"
    server = socket.socket(socket.AF_UNIX)
    try:
        server.bind(str(path))
        with pytest.raises(OSError) as caught:
            write_bytes(path, b"x")
        assert caught.value.filename == str(path) and "socket" in str(caught.value)
        assert stat.S_ISSOCK(os.lstat(path).st_mode)
    finally:
        server.close()


# --------------------------------------------------------------------------- check_writable


def test_check_writable_creates_nothing(tmp_path):
    check_writable(tmp_path / "a" / "b" / "c.png")
    check_writable(tmp_path / "file.txt")
    check_writable("/dev/null")
    assert list(tmp_path.iterdir()) == []


def test_check_writable_refuses_what_the_writer_refuses(tmp_path):
    (tmp_path / "folder").mkdir()
    (tmp_path / "file").write_text("x")
    with pytest.raises(IsADirectoryError) as caught:
        check_writable(tmp_path / "folder")
    assert caught.value.filename == str(tmp_path / "folder")
    with pytest.raises(NotADirectoryError) as caught:
        check_writable(tmp_path / "file" / "x.png")
    assert caught.value.filename == str(tmp_path / "file" / "x.png")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into any folder")
def test_check_writable_refuses_a_folder_without_write_permission(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o555)
    try:
        with pytest.raises(PermissionError):
            check_writable(locked / "new" / "x.png")
    finally:
        locked.chmod(0o755)


# --------------------------------------------------------------------------- JSON


def test_json_is_plain_and_has_no_nan(tmp_path):
    value = {
        1: np.arange(3),
        "mapping": types.MappingProxyType({"k": np.float64(2.0)}),
        "scalars": (np.float32(0.25), np.int16(-2), np.bool_(False)),
        "nonfinite": [float("nan"), np.float64("inf"), -np.inf],
    }
    expected = {
        "1": [0, 1, 2],
        "mapping": {"k": 2.0},
        "scalars": [0.25, -2, False],
        "nonfinite": [None] * 3,
    }
    assert jsonable(value) == expected
    path = write_json(tmp_path / "v.json", value)
    assert json.loads(path.read_text()) == expected
    assert "NaN" not in path.read_text() and "Infinity" not in path.read_text()


# --------------------------------------------------------------------------- every output


def all_modes(folder: Path) -> dict[str, int]:
    """The mode of every file and folder under ``folder`` (``folder`` included as ``.``)."""
    return {
        str(path.relative_to(folder)): file_mode(path)
        for path in [folder, *sorted(folder.rglob("*"))]
    }


def assert_umask_modes(folder: Path, umask: int) -> None:
    modes = all_modes(folder)
    assert len(modes) > 1
    for name, mode in modes.items():
        expected = 0o777 & ~umask if (folder / name).is_dir() else 0o666 & ~umask
        assert mode == expected, f"{name}: {mode:o}, not {expected:o} under umask {umask:03o}"


def test_every_library_output_follows_the_umask(tmp_path, umask):
    from matplotlib.figure import Figure

    from specshade.analysis.claims import write_claims_json
    from specshade.analysis.figures import save_figure
    from specshade.bench import write_json as write_bench_json
    from specshade.fitting.tables import write_tables
    from specshade.render import compare, render

    out = tmp_path / "out"
    render("sphere", "exact", 8, size=(8, 6)).save_png(out / "render" / "sphere.png")
    compare("sphere", ["schlick"], 8, out / "compare", size=(8, 8), save_images=True)
    figure = Figure(figsize=(1, 1))
    figure.add_subplot().plot([0, 1], [1, 0])
    save_figure(figure, out / "figures" / "figure.png")
    write_claims_json(out / "claims" / "claims.json", [{"id": "C1", "value": np.float64(1)}])
    write_tables({"n": [1, 2]}, out / "tables" / "tables.json")
    write_bench_json({"kernels": {"size": np.int64(4)}}, out / "bench" / "bench.json")
    assert {p.name for p in (out / "compare").iterdir()} == {
        "contact_sheet.png",
        "metrics.json",
        "schlick.png",
    }
    assert_umask_modes(out, umask)


def test_the_report_files_follow_the_umask(tmp_path, umask, monkeypatch):
    """The report's own writers (page, data files, figures) on cheap sections."""
    from matplotlib.figure import Figure

    import specshade.analysis.report as report
    from specshade.analysis.figures import save_figure

    def build_small(context):
        figure = Figure(figsize=(1, 1))
        figure.add_subplot().plot([0, 1], [0, 1])
        save_figure(figure, context.out_dir / "small.png")
        context.write_json("small.json", {"x": np.arange(2)})
        context.advance("small")
        return report.Section("small", "Small", '<img src="small.png">')

    monkeypatch.setattr(
        report, "STANDARD_SECTIONS", (report.SectionBuilder("small", 1, build_small),)
    )
    index = report.write_report(tmp_path / "report")
    assert {p.name for p in index.parent.iterdir()} == {"index.html", "small.png", "small.json"}
    assert_umask_modes(tmp_path / "report", umask)


def test_every_command_output_follows_the_umask(tmp_path, umask):
    from test_cli import run_main

    commands = [
        ["render", "--scene", "sphere", "--size", "8x6", "--out", tmp_path / "r" / "s.png"],
        [
            "compare",
            "--scene",
            "sphere",
            "--methods",
            "exact",
            "--size",
            "8x8",
            "--out",
            tmp_path / "c",
            "--save-images",
        ],
        ["glsl", "--method", "lut", "--n", "8", "--out", tmp_path / "g" / "lut.glsl"],
        ["tables", "--n-max", "1", "--out", tmp_path / "t" / "tables.json"],
    ]
    for argv in commands:
        status, _, stderr = run_main(*argv)
        assert status == 0, (argv, stderr)
    assert sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*.*")) == [
        "c/contact_sheet.png",
        "c/exact.png",
        "c/metrics.json",
        "g/lut.glsl",
        "g/lut.spec_lobe_table.npy",
        "r/s.png",
        "t/tables.json",
    ]
    for child in tmp_path.iterdir():  # tmp_path itself is made by pytest
        assert_umask_modes(child, umask)


# A process that writes one file of each writer again and again, from the moment a start file
# appears, so that two of them overlap.
CONCURRENT_WRITER = """
import pathlib, sys, time
import numpy as np
from matplotlib.figure import Figure
from specshade.analysis.claims import write_claims_json
from specshade.analysis.figures import save_figure
from specshade.bench import write_json
from specshade.fitting.tables import write_tables
from specshade.render.image import save_png

out, start, me = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2]), int(sys.argv[3])
figure = Figure(figsize=(2, 2))
figure.add_subplot().plot([0, 1], [0, me])
deadline = time.monotonic() + 120
while not start.exists() and time.monotonic() < deadline:
    time.sleep(0.005)
for i in range(15):
    save_figure(figure, out / "figure.png")
    write_claims_json(out / "claims.json", [{"id": "C1", "writer": me}])
    write_tables({"n": [me]}, out / "tables.json")
    write_json({"writer": me}, out / "bench.json")
    save_png(np.full((64, 64, 3), me, np.uint8), out / "image.png")
"""


def test_two_processes_writing_the_same_folder_both_succeed(tmp_path):
    import subprocess
    import sys
    import time

    out, start = tmp_path / "out", tmp_path / "start"
    processes = [
        subprocess.Popen(
            [sys.executable, "-c", CONCURRENT_WRITER, str(out), str(start), str(me)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for me in (1, 2)
    ]
    time.sleep(0.5)
    start.touch()
    results = [process.communicate(timeout=300) for process in processes]
    for process, (_, stderr) in zip(processes, results):
        assert process.returncode == 0, stderr
    assert sorted(p.name for p in out.iterdir()) == [
        "bench.json",
        "claims.json",
        "figure.png",
        "image.png",
        "tables.json",
    ]
    # Each file is one writer's whole file.
    assert json.loads((out / "bench.json").read_text())["writer"] in (1, 2)
    assert json.loads((out / "claims.json").read_text())[0]["writer"] in (1, 2)
    assert json.loads((out / "tables.json").read_text())["n"][0] in (1, 2)
    from PIL import Image

    assert np.asarray(Image.open(out / "image.png"))[0, 0, 0] in (1, 2)
    Image.open(out / "figure.png").verify()
