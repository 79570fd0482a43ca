"""specshade installed anywhere: a wheel built from the sources, installed into a folder of
its own, runs from any working folder with nothing read from the repository."""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import specshade
from _report_cache import seed_report_cache

REPOSITORY = Path(__file__).resolve().parents[1]
PACKAGE = REPOSITORY / "src" / "specshade"

pytestmark = [pytest.mark.install, pytest.mark.slow]


def run(argv, **kwargs) -> subprocess.CompletedProcess:
    result = subprocess.run(argv, capture_output=True, text=True, timeout=600, **kwargs)
    assert result.returncode == 0, f"{argv}\n{result.stdout}\n{result.stderr}"
    return result


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """``(wheel, site)``: the wheel built from a copy of the sources (so that no build
    output lands in the repository) and the folder it is installed into."""
    root = tmp_path_factory.mktemp("install")
    source = root / "source"
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(REPOSITORY / name, source / name)
    shutil.copytree(
        REPOSITORY / "src",
        source / "src",
        ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info"),
    )
    run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "--quiet",
            "-w",
            str(root / "dist"),
            str(source),
        ],
        cwd=source,
    )
    (wheel,) = (root / "dist").glob("specshade-*.whl")
    site = root / "site"
    run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--no-deps",
            "--no-index",
            "--quiet",
            "--target",
            str(site),
            str(wheel),
        ]
    )
    return wheel, site


def package_files() -> set[str]:
    """Every file of the package in the repository, as a path inside the wheel."""
    return {
        str(path.relative_to(PACKAGE.parent))
        for path in PACKAGE.rglob("*")
        if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".pyc"
    }


def test_the_wheel_holds_every_file_of_the_package(installed):
    wheel, _ = installed
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
    assert "specshade/fitting/data/tables.json" in names
    assert "specshade/__main__.py" in names
    assert "specshade/py.typed" in names  # the package ships its type hints
    assert "specshade/analysis/explorer_static/explorer.js" in names
    assert package_files() <= names, sorted(package_files() - names)


def test_the_installed_copy_writes_the_report_from_any_folder(
    installed, tmp_path, report_fit_cache
):
    _, site = installed
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = tmp_path / "out"
    # The fits, computed once per session by the sources' copy of the same code: the
    # installed copy's fingerprint is the same, so it reads them back.
    seed_report_cache(report_fit_cache, out)
    # PYTHONPATH comes before the editable install of the development environment.
    env = {**os.environ, "PYTHONPATH": str(site)}
    env.pop("SPECSHADE_MESHES", None)
    which = run(
        [sys.executable, "-c", "import specshade; print(specshade.__file__)"],
        cwd=elsewhere,
        env=env,
    )
    assert Path(which.stdout.strip()).is_relative_to(site)
    old_umask = os.umask(0o022)
    try:
        run(
            [
                sys.executable,
                "-m",
                "specshade",
                "report",
                "--no-bench",
                "--no-renders",
                "--out",
                str(out),
            ],
            cwd=elsewhere,
            env=env,
        )
        run(
            [
                sys.executable,
                "-m",
                "specshade",
                "render",
                "--scene",
                "teapot",
                "--size",
                "32x24",
                "--out",
                str(out / "teapot.png"),
            ],
            cwd=elsewhere,
            env=env,
        )
    finally:
        os.umask(old_umask)
    assert (out / "index.html").read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    for name in (
        "claims.json",
        "methods.json",
        "lut_size.json",
        "fig1_taylor.png",
        "teapot.png",
        "explorer.html",
    ):
        assert (out / name).stat().st_size > 0, name
    for path in [out, *out.rglob("*")]:
        mode = stat.S_IMODE(path.stat().st_mode)
        assert mode & 0o044 == 0o044, f"{path} is {mode:o}: not readable by others"
    assert list(elsewhere.iterdir()) == []  # nothing written into the working folder


def test_python_dash_m_runs_the_command(installed, tmp_path):
    _, site = installed
    env = {**os.environ, "PYTHONPATH": str(site)}
    result = run([sys.executable, "-m", "specshade", "--version"], cwd=tmp_path, env=env)
    assert result.stdout.strip() == f"specshade {specshade.__version__}"
    failed = subprocess.run(
        [sys.executable, "-m", "specshade", "fit", "--method", "nope", "--n", "2"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
    )
    assert failed.returncode == 2
    assert failed.stderr.startswith("specshade: error: unknown method 'nope'")


def test_no_module_reads_files_beside_the_repository():
    """Only the optional shared mesh folder (``render/scene.py``) is looked for outside the
    package; everything else read at run time is package data."""
    offenders = []
    for path in PACKAGE.rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        if ("parents[" in text or "../shared" in text or "__file__" in text) and (
            path.relative_to(PACKAGE).as_posix() != "render/scene.py"
        ):
            offenders.append(path.relative_to(PACKAGE).as_posix())
    assert offenders == []
