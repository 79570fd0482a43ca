"""``specshade best`` and ``specshade tables --families``."""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest

import specshade
from specshade.fitting.family_tables import family_table_path
from test_cli import assert_one_line_error, invoke, run_main


def test_best_prints_formula_errors_cost_and_code():
    out = invoke("best", "--n", "64", "--max-mul", "5", "--criterion", "absolute").stdout
    result = specshade.best(64, max_multiplications=5, criterion="absolute")
    assert f"method      {result.method}" in out
    assert f"{255 * result.max_absolute_error:.4g}/255" in out
    assert f"{result.operation_counts['multiplications']} multiplications" in out
    assert "float spec_lobe(float t)" in out  # GLSL by default


def test_best_json_holds_the_result_and_compiling_code(tmp_path):
    out = invoke("best", "--n", "256", "--max-mul", "4", "--lang", "c", "--json").stdout
    data = json.loads(out)
    result = specshade.best(256, max_multiplications=4)
    assert data["method"] == result.method and data["options"] == result.options
    assert data["max_relative_error"] == pytest.approx(result.max_relative_error, rel=1e-12)
    assert data["language"] == "c" and "static inline float spec_lobe(float t)" in data["code"]
    if shutil.which("cc") is None:
        return
    source = tmp_path / "lobe.c"
    source.write_text(
        data["code"] + '\n#include <stdio.h>\nint main(void) { printf("%.9g\\n",'
        " spec_lobe(0.999f)); return 0; }\n"
    )
    binary = tmp_path / "lobe"
    subprocess.run(
        ["cc", "-std=c99", "-O2", "-ffp-contract=off", "-o", str(binary), str(source), "-lm"],
        check=True,
    )
    printed = float(
        subprocess.run([str(binary)], capture_output=True, text=True, check=True).stdout
    )
    expected = specshade.specular(np.float32(0.999), 256, result.method, **result.options)
    assert np.float32(printed) == expected


@pytest.mark.parametrize(
    ("arguments", "words"),
    [
        (["--n", "64", "--max-mul", "0"], "no lobe formula fits"),
        (["--n", "64", "--max-mul", "4", "--criterion", "median"], "criterion = 'median'"),
        (["--n", "64", "--max-mul", "4", "--lang", "cuda"], "unknown language 'cuda'"),
        (["--n", "2000", "--max-mul", "4"], "outside the supported range"),
        (["--n", "64", "--max-mul", "-3"], "max_multiplications = -3"),
        (["--n", "64", "--max-mul", "4", "--epicenter", "2"], "epicenter = 2.0 is outside"),
        (["--n", "64", "--max-mul", "4", "--max-abs", "0"], "--max-abs '0': give a number in"),
        (["--n", "64", "--max-mul", "4", "--max-abs", "x/255"], "--max-abs 'x/255'"),
        (["--n", "64", "--max-mul", "4", "--max-abs", "1/0"], "--max-abs '1/0'"),
        (["--n", "64", "--max-mul", "4", "--max-abs", "nan"], "--max-abs 'nan'"),
        (
            ["--n", "300", "--max-mul", "1", "--max-abs", "0.1/255"],
            "smallest bound one meets is",
        ),
    ],
)
def test_best_bad_arguments_give_one_line(arguments, words):
    status, _, stderr = run_main("best", *arguments)
    assert words in assert_one_line_error(status, stderr)


def test_best_takes_the_bound_and_the_display_criterion():
    out = invoke("best", "--n", "300", "--max-mul", "4", "--max-abs", "4/255").stdout
    result = specshade.best(300, max_multiplications=4, max_absolute_error=4 / 255)
    assert f"{255 * result.max_absolute_error:.4g}/255 on [0, 1] (held to 4/255)" in out
    assert f"{100 * result.max_relative_error:.4g} %" in out
    data = json.loads(
        invoke("best", "--n", "64", "--max-mul", "6", "--criterion", "display", "--json").stdout
    )
    chosen = specshade.best(64, max_multiplications=6, criterion="display")
    assert data["criterion"] == "display" and data["bound"] is None
    assert data["max_display_error"] == pytest.approx(chosen.max_display_error, rel=1e-12)
    assert (
        f"display     {chosen.max_display_error:.3g} sRGB steps"
        in invoke("best", "--n", "64", "--max-mul", "6", "--criterion", "display").stdout
    )


def test_fit_takes_the_bound():
    out = invoke("fit", "--method", "pow2-poly", "--n", "300", "--max-abs", "none").stdout
    assert "held to" not in out
    out = invoke("fit", "--method", "pow2-poly", "--n", "300").stdout
    assert "held to" in out and "|f - t**n| <= 1/255" in out
    status, _, stderr = run_main(
        "fit", "--method", "pow2-poly", "--n", "300", "--option", "max_absolute_error=0.1"
    )
    assert "give the bound as --max-abs E" in assert_one_line_error(status, stderr)
    status, _, stderr = run_main(
        "fit",
        "--method",
        "pow2-poly",
        "--n",
        "300",
        "--option",
        "degree=4",
        "--option",
        "squarings=0",
    )
    assert "smallest bound it meets is" in assert_one_line_error(status, stderr)


def test_tables_families_regenerates_a_short_file(tmp_path):
    shipped = family_table_path().read_bytes()
    out = tmp_path / "families.json"
    stdout = invoke(
        "tables", "--families", "--out", str(out), "--n-max", "1", "--jobs", "1"
    ).stdout
    assert str(out) in stdout
    tables = json.loads(out.read_text())
    assert tables["n"] == [1]
    # n = 1: t itself is 1 - x, which a base raised to a power cannot be; the relative
    # cubic with one squaring cannot hold 1/255 there and says what it holds instead.
    cubic = tables["columns"]["pow2-poly/3/1/relative"]
    assert cubic["least_bound"][0] * 255 == pytest.approx(3.82, abs=0.01)
    assert cubic["bound"][0] == pytest.approx(1.01 * cubic["least_bound"][0])
    assert family_table_path().read_bytes() == shipped


@pytest.mark.parametrize(
    ("arguments", "words"),
    [
        (["--families", "--n-max", "3"], "short of n = 1024"),
        (["--families", "--jobs", "0", "--n-max", "1", "--out", "x.json"], "--jobs 0"),
        (["--n-max", "300", "--out", "x.json"], "--n-max 300"),
        (["--scheduler", "tcp://127.0.0.1:9"], "--scheduler runs the family tables"),
        (["--points", "--families"], "give one"),
        (["--points", "--n-max", "3"], "--n-max does not apply"),
        (["--points", "--jobs", "0", "--out", "x.json"], "--jobs 0"),
    ],
)
def test_tables_families_bad_arguments(arguments, words):
    status, _, stderr = run_main("tables", *arguments)
    assert words in assert_one_line_error(status, stderr)


@pytest.mark.slow
def test_sigterm_stops_the_workers_of_a_parallel_fit(tmp_path):
    """SIGTERM to ``tables --families --jobs 2`` ends it as Ctrl-C does: status 143, one
    line, no file, and no worker process left computing."""
    import os
    import signal
    import sys
    import time

    import psutil

    out = tmp_path / "families.json"
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "specshade",
            "tables",
            "--families",
            "--n-max",
            "300",
            "--jobs",
            "2",
            "--out",
            str(out),
        ],
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
    )
    parent = psutil.Process(process.pid)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        busy = [c for c in parent.children(recursive=True) if "loky" in " ".join(c.cmdline())]
        if len(busy) >= 2:
            break
        time.sleep(0.2)
    assert len(busy) >= 2, "the workers never started"
    time.sleep(1.0)
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 143
    assert "specshade: error: terminated" in stderr and "Traceback" not in stderr
    gone, alive = psutil.wait_procs(busy, timeout=30)
    assert not alive, f"workers left: {[p.pid for p in alive]}"
    assert not out.exists()
