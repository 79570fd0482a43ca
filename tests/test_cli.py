"""Tests of the ``specshade`` command line (:mod:`specshade.cli`)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import specshade
from specshade.cli import cli, main
from specshade.cli.common import method_record, parse_exponent_list, parse_option_value
from specshade.fitting.tables import fit_on_demand, table_path

RELATIVE_TOLERANCE = 1e-9
MEASURE_KEYS = {
    "method",
    "n",
    "params",
    "max_rel_error",
    "max_abs_error",
    "monotonic",
    "multiplications",
    "divisions",
    "transcendentals",
}


def invoke(*args: str):
    """Run ``cli`` through click's test runner (standalone mode); fail on any exception."""
    result = CliRunner().invoke(cli, [str(arg) for arg in args], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    return result


def run_main(*args: str) -> tuple[int, str, str]:
    """Run :func:`specshade.cli.main` as the console script does: ``(status, stdout, stderr)``."""
    runner = CliRunner()
    with runner.isolation() as (stdout, stderr, _):
        status = main([str(arg) for arg in args])
        sys.stdout.flush()
        sys.stderr.flush()
    return status, stdout.getvalue().decode(), stderr.getvalue().decode()


def assert_one_line_error(status: int, stderr: str, expected_status: int | None = None) -> str:
    assert status != 0
    if expected_status is not None:
        assert status == expected_status, stderr
    assert "Traceback" not in stderr
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("specshade: error: "), stderr
    assert "Usage:" not in lines[0]
    return lines[0]


# --------------------------------------------------------------------------- option parsing


@pytest.mark.parametrize(
    "text, value",
    [
        ("3", 3),
        ("-2", -2),
        ("0.25", 0.25),
        ("1e-3", 1e-3),
        ("none", None),
        ("None", None),
        ("true", True),
        ("false", False),
        ("corrected", "corrected"),
        ("", ""),
    ],
)
def test_option_values_are_typed(text, value):
    parsed = parse_option_value(text)
    assert parsed == value
    assert type(parsed) is type(value)


@pytest.mark.parametrize(
    "text, values",
    [
        ("2,8,32", [2, 8, 32]),
        ("1..5", [1, 2, 3, 4, 5]),
        ("1..4,8,16", [1, 2, 3, 4, 8, 16]),
        ("3..3", [3]),
        ("2.5, 4", [2.5, 4]),
        ("4,1..4", [4, 1, 2, 3]),
    ],
)
def test_exponent_lists_and_ranges(text, values):
    assert parse_exponent_list(text) == values


# --------------------------------------------------------------------------- methods


def test_methods_json_equals_the_registry():
    listed = json.loads(invoke("methods", "--json").stdout)
    assert [entry["name"] for entry in listed] == specshade.method_names()
    for entry, name in zip(listed, specshade.method_names()):
        record = specshade.get_method(name)
        assert entry["formula"] == record.formula
        assert entry["reference"] == record.reference
        assert entry["monotonic"] is record.monotonic
        assert entry["options"] == record.options
        assert entry["n_range"] == list(record.n_range)
    registry = [specshade.get_method(name) for name in specshade.method_names()]
    assert listed == [method_record(record) for record in registry]


def test_methods_table_lists_every_method():
    output = invoke("methods").stdout
    for name in specshade.method_names():
        assert name in output
    # The lut row shows its narrower exponent range and its options with defaults.
    assert "1..256" in output and "samples=1024" in output


# --------------------------------------------------------------------------- fit


def test_fit_schlick_is_exact_for_n_1():
    # t / (1 - 1 t + t) = t = t**1 exactly.
    result = json.loads(invoke("fit", "--method", "schlick", "--n", "1", "--json").stdout)
    assert result["method"] == "schlick"
    assert result["n"] == 1.0
    assert result["max_relative_error"] == 0.0
    assert result["monotonic"] is True
    assert result["params"] == {}


def test_fit_json_matches_the_library():
    result = json.loads(invoke("fit", "--method", "Scaled_Schlick", "--n", "64", "--json").stdout)
    expected = specshade.fit("scaled-schlick", 64).to_dict()
    assert result["method"] == "scaled-schlick"
    assert result["params"]["a"] == pytest.approx(expected["params"]["a"], rel=RELATIVE_TOLERANCE)
    assert result["max_relative_error"] == pytest.approx(
        expected["max_relative_error"], rel=RELATIVE_TOLERANCE
    )
    assert result["argmax_t"] == pytest.approx(expected["argmax_t"], rel=RELATIVE_TOLERANCE)
    assert result["argmax_theta_degrees"] == pytest.approx(math.degrees(expected["argmax_theta"]))
    assert result["max_absolute_error"] == pytest.approx(
        expected["max_absolute_error"], rel=RELATIVE_TOLERANCE
    )


def test_fit_passes_typed_options_and_the_epicenter():
    result = json.loads(
        invoke(
            "fit",
            "--method",
            "lut",
            "--n",
            "8",
            "--epicenter",
            "0.5",
            "--option",
            "samples=64",
            "--option",
            "interpolation=nearest",
            "--json",
        ).stdout
    )
    expected = specshade.fit("lut", 8, 0.5, samples=64, interpolation="nearest")
    assert result["epicenter"] == 0.5
    assert result["params"]["samples"] == 64
    assert result["params"]["interpolation"] == "nearest"
    assert result["max_relative_error"] == pytest.approx(expected.max_relative_error)


def test_fit_table_shows_percent_and_degrees():
    output = invoke("fit", "--method", "schlick", "--n", "2").stdout
    expected = specshade.fit("schlick", 2)
    assert f"{100 * expected.max_relative_error:.4g} %" in output
    assert f"{math.degrees(expected.argmax_theta):.4g} deg" in output
    assert f"({255 * expected.max_absolute_error:.4g}/255) on [0, 1]" in output
    assert "monotonic" in output


# --------------------------------------------------------------------------- errors


def test_errors_schlick_n2_matches_an_independent_grid():
    output = invoke("errors", "--methods", "exact,schlick", "--n", "2", "--json").stdout
    records = json.loads(output)
    assert [(r["method"], r["n"]) for r in records] == [("exact", 2), ("schlick", 2)]
    for record in records:
        assert MEASURE_KEYS <= set(record)
    exact, schlick = records
    assert exact["max_rel_error"] == 0.0
    assert exact["monotonic"] is True
    # Schlick for n = 2 is t / (2 - t); its relative error on t**2 >= 0.6.
    t = np.linspace(math.sqrt(0.6), 1.0, 1_000_001)
    grid_error = float(np.max(np.abs(t / (2.0 - t) / t**2 - 1.0)))
    assert schlick["max_rel_error"] == pytest.approx(grid_error, rel=RELATIVE_TOLERANCE)
    assert schlick["monotonic"] is True
    assert schlick["divisions"] == 1
    assert schlick["transcendentals"] == 0


def test_errors_expands_ranges_for_every_method():
    records = json.loads(invoke("errors", "--methods", "all", "--n", "1..2,8", "--json").stdout)
    pairs = [(r["method"], r["n"]) for r in records]
    assert pairs == [(name, n) for name in specshade.method_names() for n in (1, 2, 8)]


def test_errors_table_lists_each_record():
    output = invoke("errors", "--methods", "exact,schlick", "--n", "2,8").stdout
    assert output.count("exact") == 2 and output.count("schlick") == 2
    assert "%" in output


# --------------------------------------------------------------------------- tables


def test_tables_quick_regeneration_matches_fits_on_demand(tmp_path):
    shipped = table_path().read_bytes()
    out = tmp_path / "new" / "x.json"
    result = invoke("tables", "--out", str(out), "--n-max", "3")
    assert str(out) in result.stdout
    tables = json.loads(out.read_text())
    assert tables["n"] == [1, 2, 3]
    assert tables["epicenter"] == 0.6
    columns = [("scaled-schlick", None, tables["scaled-schlick"])] + [
        (method, j, tables[method][str(j)])
        for method in ("pow2-schlick", "pow2-linear")
        for j in range(6)
    ]
    for method, j, column in columns:
        for index, n in enumerate(tables["n"]):
            parameter, error = fit_on_demand(method, float(n), j, 0.6)
            assert column["parameter"][index] == pytest.approx(parameter, rel=1e-12), (
                method,
                j,
                n,
            )
            assert column["max_relative_error"][index] == pytest.approx(error, rel=1e-9, abs=1e-15)
    assert table_path().read_bytes() == shipped


def test_tables_help_documents_the_quick_option():
    assert "--n-max" in invoke("tables", "--help").stdout


# --------------------------------------------------------------------------- report


def _fake_write_report(calls: list, returns_directory: bool):
    def write_report(out_dir, progress=None, extra_sections=()):
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "index.html").write_text("<html></html>")
        calls.append(("extra", [builder.name for builder in extra_sections]))
        for done, step in enumerate(("figures", "tables", "claims"), start=1):
            calls.append((step, done, 3))
            progress(step, done, 3)
        return out_dir if returns_directory else out_dir / "index.html"

    return write_report


@pytest.mark.parametrize("returns_directory", [False, True])
def test_report_reports_progress_and_the_index(tmp_path, monkeypatch, returns_directory):
    import specshade.analysis.report as report_module

    calls: list = []
    monkeypatch.setattr(
        report_module, "write_report", _fake_write_report(calls, returns_directory)
    )
    out = tmp_path / "report"
    status, stdout, stderr = run_main("report", "--out", str(out))
    assert status == 0, stderr
    assert calls == [
        ("extra", ["renders", "benchmark"]),
        ("figures", 1, 3),
        ("tables", 2, 3),
        ("claims", 3, 3),
    ]
    assert str(out / "index.html") in stdout
    assert "Traceback" not in stderr


def test_report_sections_can_be_left_out(tmp_path, monkeypatch):
    import specshade.analysis.report as report_module

    calls: list = []
    monkeypatch.setattr(report_module, "write_report", _fake_write_report(calls, True))
    status, _, stderr = run_main(
        "report", "--out", str(tmp_path / "r"), "--no-renders", "--no-bench"
    )
    assert status == 0, stderr
    assert calls[0] == ("extra", [])


def test_report_refuses_an_existing_file(tmp_path):
    existing = tmp_path / "a-file"
    existing.write_text("not a directory")
    status, _, stderr = run_main("report", "--out", str(existing))
    line = assert_one_line_error(status, stderr)
    assert "a-file" in line
    assert existing.read_text() == "not a directory"


def test_report_without_its_module_is_one_line(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "specshade.analysis.report", None)
    status, _, stderr = run_main("report", "--out", str(tmp_path / "report"))
    assert "report" in assert_one_line_error(status, stderr, 1)


# --------------------------------------------------------------------------- bad arguments


@pytest.mark.parametrize(
    "args, fragment, status",
    [
        (["fit", "--method", "foo", "--n", "2"], "unknown method 'foo'; valid methods are:", 2),
        (["errors", "--methods", "exact,foo", "--n", "2"], "unknown method 'foo'", 2),
        (["fit", "--method", "lut", "--n", "300"], "'lut'", 2),
        (["errors", "--methods", "all", "--n", "250..260"], "n = 257", 2),
        (["fit", "--method", "exact", "--n", "2000"], "2000", 2),
        (["fit", "--method", "exact", "--n", "0.5"], "0.5", 2),
        (["fit", "--method", "exact", "--n", "nan"], "nan", 2),
        (["fit", "--method", "exact", "--n", "abc"], "'abc' is not a number", 2),
        (["errors", "--methods", "exact", "--n", "2,x"], "'x' is not a number", 2),
        (["errors", "--methods", "exact", "--n", "5..2"], "'5..2'", 2),
        (["errors", "--methods", "exact", "--n", "1..x"], "'1..x'", 2),
        (["errors", "--methods", "exact", "--n", "1.."], "'1..'", 2),
        (["errors", "--methods", "exact", "--n", "1..1025"], "1025", 2),
        (["errors", "--methods", "exact", "--n", "2,,3"], "empty item", 2),
        (["fit", "--method", "exact", "--n", "2", "--option", "k=2"], "does not accept option", 2),
        (["errors", "--methods", "all", "--n", "2", "--option", "k=2"], "does not accept", 2),
        (["fit", "--method", "lut", "--n", "2", "--option", "samples"], "malformed --option", 2),
        (["fit", "--method", "lut", "--n", "2", "--option", "=3"], "malformed --option", 2),
        (
            [
                "fit",
                "--method",
                "lut",
                "--n",
                "2",
                "--option",
                "samples=8",
                "--option",
                "k=1",
                "--option",
                "samples=9",
            ],
            "more than once",
            2,
        ),
        (["fit", "--method", "lut", "--n", "2", "--option", "samples=1"], "samples", 1),
        (["fit", "--method", "lut", "--n", "2", "--option", "interpolation=cubic"], "cubic", 1),
        (["fit", "--n", "2"], "--method", 2),
        (["fit", "--method", "exact"], "--n", 2),
        (["errors", "--n", "2"], "--methods", 2),
        (["fit", "--method", "exact", "--n", "2", "--epicenter", "1.5"], "epicenter = 1.5", 2),
        (["fit", "--method", "exact", "--n", "2", "--epicenter", "x"], "--epicenter", 2),
        (["tables", "--n-max", "3"], "--out", 2),
        (["tables", "--n-max", "0"], "--n-max", 2),
        (["bogus"], "bogus", 2),
        (["fit", "--jsn"], "--jsn", 2),
    ],
)
def test_bad_arguments_give_one_line(args, fragment, status):
    code, stdout, stderr = run_main(*args)
    line = assert_one_line_error(code, stderr, status)
    assert fragment in line
    assert stdout == ""


def test_unwritable_tables_path_gives_one_line(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    status, _, stderr = run_main("tables", "--out", str(blocker / "x.json"), "--n-max", "1")
    assert "a-file" in assert_one_line_error(status, stderr)


def test_tables_refuse_a_directory(tmp_path):
    status, _, stderr = run_main("tables", "--out", str(tmp_path), "--n-max", "1")
    assert_one_line_error(status, stderr)


def test_help_and_version_exit_zero():
    status, stdout, _ = run_main("--help")
    assert status == 0 and "errors" in stdout and "report" in stdout
    status, stdout, _ = run_main("fit", "--help")
    assert status == 0 and "--option" in stdout
    status, stdout, _ = run_main("--version")
    assert status == 0 and stdout.strip() == f"specshade {specshade.__version__}"
    status, stdout, _ = run_main()
    assert status == 0 and "Usage:" in stdout


# --------------------------------------------------------------------------- real processes


def _console_script() -> Path:
    return Path(sys.executable).with_name("specshade")


def test_module_runs_as_a_process():
    completed = subprocess.run(
        [
            sys.executable,
            "-m",
            "specshade.cli",
            "fit",
            "--method",
            "schlick",
            "--n",
            "1",
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert completed.returncode == 0, completed.stderr
    assert json.loads(completed.stdout)["max_relative_error"] == 0.0


def test_process_error_is_one_line():
    completed = subprocess.run(
        [sys.executable, "-m", "specshade.cli", "errors", "--methods", "foo", "--n", "2"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert_one_line_error(completed.returncode, completed.stderr, 2)
    assert "unknown method 'foo'" in completed.stderr


@pytest.mark.skipif(not _console_script().exists(), reason="console script not installed")
def test_console_script():
    completed = subprocess.run(
        [str(_console_script()), "--version"], capture_output=True, text=True, timeout=120
    )
    assert completed.returncode == 0, completed.stderr
    assert completed.stdout.strip() == f"specshade {specshade.__version__}"
    completed = subprocess.run(
        [str(_console_script()), "fit", "--method", "lut", "--n", "300"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    line = assert_one_line_error(completed.returncode, completed.stderr, 2)
    assert "'lut'" in line and "300" in line
