"""The benchmark runs on a tiny size and produces well-formed output (no timing is asserted)."""

from __future__ import annotations

import json
import os
import time

import numpy as np
import pytest
from click.testing import CliRunner

import specshade
from specshade.bench import (
    frame_benchmark,
    kernel_benchmark,
    machine_description,
    run_benchmark,
    write_json,
)
from specshade.bench.kernels import Timing, time_call
from specshade.cli import cli, main

pytestmark = pytest.mark.slow  # benchmark runs


@pytest.fixture(scope="module")
def tiny():
    return kernel_benchmark(
        methods=["exact", "schlick", "pow2-schlick", "lut"],
        exponents=(64, 300),
        size=4096,
        repeats=2,
    )


def test_records_cover_every_method_and_exponent(tiny):
    pairs = {(r["method"], r["n"]) for r in tiny["methods"]}
    # The table covers n <= 256 only, so lut has no record at n = 300.
    assert pairs == {(m, n) for m in ("exact", "schlick", "pow2-schlick") for n in (64, 300)} | {
        ("lut", 64)
    }
    assert set(tiny["baselines"]) == {"64", "300"}
    assert tiny["size"] == 4096 and tiny["dtype"] == "float32"


def test_ratios_are_consistent_with_the_timings(tiny):
    for record in tiny["methods"]:
        baseline = tiny["baselines"][str(record["n"])]
        power = baseline["numpy_power"]["median"]
        assert record["compiled_vs_numpy_power"] == pytest.approx(
            power / record["compiled"]["median"]
        )
        for path in ("numpy", "compiled"):
            timing = record[path]
            assert 0 < timing["low"] <= timing["median"] <= timing["high"]
            assert timing["mvalues_per_s"] == pytest.approx(4096 / timing["median"] / 1e6)
        assert record["compiled_vs_copy_floor"] > 0


def test_errors_are_the_fitters(tiny):
    for record in tiny["methods"]:
        expected = specshade.fit(record["method"], record["n"]).max_relative_error
        assert record["max_rel_error"] == expected
    exact = [r for r in tiny["methods"] if r["method"] == "exact"]
    assert all(r["max_rel_error"] == 0.0 for r in exact)


def test_json_round_trip(tiny, tmp_path):
    path = write_json({"kernels": tiny}, tmp_path / "deep" / "bench.json")
    assert json.loads(path.read_text()) == json.loads(json.dumps({"kernels": tiny}))
    assert not list(path.parent.glob("*.tmp"))


def test_machine_description():
    info = machine_description()
    assert info["logical_cores"] >= 1 and info["numpy"] == np.__version__
    assert isinstance(info["cpu"], str) and info["cpu"]


def test_time_call_counts_every_repeat():
    calls = []
    timing = time_call(lambda: calls.append(1), 10, 3)
    assert len(calls) == 4  # one warm-up, three timed
    assert isinstance(timing, Timing) and timing.low <= timing.median <= timing.high


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"size": 0}, "size"),
        ({"size": 2.5}, "size"),
        ({"repeats": 0}, "repeats"),
        ({"methods": ["nope"]}, "valid methods"),
    ],
)
def test_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        kernel_benchmark(**{"size": 64, "repeats": 1, **kwargs})


def test_run_benchmark_runs_kernels_then_frames():
    result = run_benchmark(size=256, repeats=1, frames=False)
    assert set(result) == {"kernels"} and result["kernels"]["size"] == 256
    result = run_benchmark(quick=True, size=256, frame_size=(64, 48))
    assert set(result) == {"kernels", "frames"}
    assert result["frames"]["size"] == [64, 48] and result["frames"]["repeats"] == 3


def test_frame_benchmark_records():
    frames = frame_benchmark(
        scenes=("sphere", "no-such-scene"), size=(48, 32), repeats=2, gl=False
    )
    assert [(r["scene"], r["method"]) for r in frames["records"]] == [
        ("sphere", "exact"),
        ("sphere", "pow2-schlick"),
    ]
    exact, fast = frames["records"]
    assert fast["speedup_vs_exact"] == pytest.approx(exact["median"] / fast["median"])
    for record in frames["records"]:
        assert record["mpixels_per_s"] == pytest.approx(48 * 32 / record["median"] / 1e6)
        assert record["backend"] == "software"
    assert frames["skipped"][0]["scene"] == "no-such-scene"
    assert "no-such-scene" in frames["skipped"][0]["reason"]


@pytest.mark.parametrize("kwargs", [{"size": (0, 10)}, {"repeats": 0}])
def test_frame_benchmark_bad_arguments(kwargs):
    with pytest.raises(ValueError):
        frame_benchmark(scenes=("sphere",), **{"size": (16, 16), **kwargs})


def test_cli_bench_writes_json(tmp_path):
    out = tmp_path / "b.json"
    result = CliRunner().invoke(
        cli, ["bench", "--size", "512", "--frame-size", "40x30", "--json", str(out)]
    )
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert {r["method"] for r in data["kernels"]["methods"]} == set(specshade.method_names())
    assert "pow2-schlick" in result.output
    # The default scenes are built in: timed on any machine, none skipped.
    assert {r["scene"] for r in data["frames"]["records"]} == {"teapot", "knot"}
    assert data["frames"]["skipped"] == []


def test_cli_bench_bad_size(capsys):
    assert main(["bench", "--size", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("specshade: error:")


def test_frame_benchmark_with_gl():
    from specshade.gl import gl_available

    available, reason = gl_available()
    if not available:
        if os.environ.get("CI"):
            pytest.fail(f"OpenGL must run in CI: {reason}")
        pytest.skip(reason)
    frames = frame_benchmark(scenes=("sphere",), size=(48, 32), repeats=2)
    assert frames["gl"]["available"] and frames["gl"]["renderer"]
    backends = [(r["method"], r["backend"]) for r in frames["records"]]
    assert backends == [
        ("exact", "software"),
        ("exact", "gl"),
        ("pow2-schlick", "software"),
        ("pow2-schlick", "gl"),
    ]
    software = {r["method"]: r for r in frames["records"] if r["backend"] == "software"}
    driver = {r["method"]: r for r in frames["records"] if r["backend"] == "gl"}
    for method in ("exact", "pow2-schlick"):
        assert software[method]["software_vs_gl"] == pytest.approx(
            software[method]["median"] / driver[method]["median"]
        )
        assert 0 < driver[method]["low"] <= driver[method]["median"] <= driver[method]["high"]
        assert driver[method]["draw_median"] > 0
    assert driver["pow2-schlick"]["speedup_vs_exact"] == pytest.approx(
        driver["exact"]["median"] / driver["pow2-schlick"]["median"]
    )


def test_full_run_times_frames_of_every_method():
    result = run_benchmark(size=64, repeats=1, frame_size=(16, 12))
    software = [r["method"] for r in result["frames"]["records"] if r["backend"] == "software"]
    # The teapot and knot frames: built-in scenes, so never skipped.
    assert [r["scene"] for r in result["frames"]["records"] if r["backend"] == "software"] == [
        scene for scene in ("teapot", "knot") for _ in specshade.method_names()
    ]
    assert software == list(specshade.method_names()) * 2
    assert result["frames"]["skipped"] == []


def test_the_public_call_is_timed_beside_its_kernel(tiny):
    for record in tiny["methods"]:
        for path in ("kernel_allocating", "public", "public_out"):
            timing = record[path]
            assert 0 < timing["low"] <= timing["median"] <= timing["high"]
            assert timing["mvalues_per_s"] == pytest.approx(4096 / timing["median"] / 1e6)
        # Per-round ratios (each a kernel's time over the public call's), so only bounded by
        # the extremes of the two timings.
        for ratio, kernel, public in (
            ("public_vs_kernel", "kernel_allocating", "public"),
            ("public_out_vs_kernel", "compiled", "public_out"),
        ):
            low = record[kernel]["low"] / record[public]["high"]
            high = record[kernel]["high"] / record[public]["low"]
            assert low <= record[ratio] <= high


def test_the_cli_table_shows_the_public_call_ratios(tiny):
    from rich.console import Console

    from specshade.cli.report import _bench_table

    console = Console(width=250, record=True)
    console.print(_bench_table(tiny))
    text = console.export_text()
    assert "specular / kernel" in text and "out= / kernel" in text
    for record in tiny["methods"]:
        assert f"{record['public_vs_kernel']:.2f}" in text


def test_time_alternating_times_every_function_every_round():
    from specshade.bench.kernels import time_alternating

    calls = []
    timings, rounds = time_alternating(
        [lambda: calls.append("a"), lambda: calls.append("b")], 10, 3
    )
    assert calls == ["a", "b", "a", "b", "b", "a", "a", "b"]  # warm-up, then alternating order
    assert [len(r) for r in rounds] == [3, 3] and len(timings) == 2


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"frame_size": (0, 0)}, "width"),
        ({"frame_size": (64, 9000)}, "height"),
        ({"frame_size": "big"}, "size"),
        ({"size": 0}, "size"),
        ({"size": 1.5}, "size"),
        ({"repeats": 0}, "repeats"),
        ({"repeats": True}, "repeats"),
        ({"quick": "yes"}, "quick"),
        ({"frames": None}, "frames"),
        ({"progress": 3}, "progress"),
    ],
)
def test_run_benchmark_checks_every_argument_before_any_timing(monkeypatch, kwargs, match):
    import specshade.bench as bench

    def no_timing(*args, **kwargs):
        raise AssertionError("a kernel was timed before the arguments were checked")

    monkeypatch.setattr(bench, "kernel_benchmark", no_timing)
    monkeypatch.setattr(bench, "frame_benchmark", no_timing)
    with pytest.raises(ValueError, match=match):
        run_benchmark(**{"size": 64, "repeats": 1, **kwargs})


@pytest.mark.parametrize("frame_size", ["0x0", "0x10", "10x0", "9000x10", "axb"])
def test_cli_bench_refuses_a_bad_frame_size_before_any_timing(monkeypatch, capsys, frame_size):
    import specshade.cli.report as report

    def no_timing(*args, **kwargs):
        raise AssertionError("the benchmark ran before --frame-size was checked")

    monkeypatch.setattr(report, "run_benchmark", no_timing)
    assert main(["bench", "--quick", "--frame-size", frame_size]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("specshade: error:") and frame_size in err[0]


def test_time_alternating_runs_more_rounds_within_its_budget():
    from specshade.bench.kernels import time_alternating

    _, rounds = time_alternating([lambda: None, lambda: None], 10, 3, budget=0.05, max_rounds=40)
    assert [len(r) for r in rounds] == [40, 40]  # short calls: the cap, not the budget
    _, rounds = time_alternating([lambda: time.sleep(0.02)], 10, 2, budget=0.01)
    assert len(rounds[0]) == 2  # long calls: the repeats asked for
