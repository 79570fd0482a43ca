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
    ],
)
def test_best_bad_arguments_give_one_line(arguments, words):
    status, _, stderr = run_main("best", *arguments)
    assert words in assert_one_line_error(status, stderr)


def test_tables_families_regenerates_a_short_file(tmp_path):
    shipped = family_table_path().read_bytes()
    out = tmp_path / "families.json"
    stdout = invoke(
        "tables", "--families", "--out", str(out), "--n-max", "1", "--jobs", "1"
    ).stdout
    assert str(out) in stdout
    tables = json.loads(out.read_text())
    assert tables["n"] == [1]
    # n = 1: t itself is the quartic 1 - x, and 2^(-lambda x) matches t best at one lambda.
    quartic = tables["columns"]["pow2-poly/4/0/absolute"]
    assert quartic["error"][0] < 1e-12
    assert quartic["coefficients"][0] == pytest.approx([-1.0, 0.0, 0.0, 0.0], abs=1e-9)
    assert family_table_path().read_bytes() == shipped


@pytest.mark.parametrize(
    ("arguments", "words"),
    [
        (["--families", "--n-max", "3"], "short of n = 1024"),
        (["--families", "--jobs", "0", "--n-max", "1", "--out", "x.json"], "--jobs 0"),
        (["--n-max", "300", "--out", "x.json"], "--n-max 300"),
    ],
)
def test_tables_families_bad_arguments(arguments, words):
    status, _, stderr = run_main("tables", *arguments)
    assert words in assert_one_line_error(status, stderr)
