"""The report's extra sections: comparisons as pictures and a benchmark run."""

from __future__ import annotations

import json

import pytest

from specshade.analysis.report import ReportContext
from specshade.analysis.report_extras import (
    benchmark_section,
    default_extra_sections,
    renderer_section,
)
from specshade.render import compare
from specshade.render.scene import GENERATED_SCENES

pytestmark = pytest.mark.slow  # the report's renderer and benchmark sections


def test_default_sections():
    assert [b.name for b in default_extra_sections()] == ["renders", "benchmark"]
    assert [b.name for b in default_extra_sections(renders=False)] == ["benchmark"]
    assert default_extra_sections(renders=False, bench=False) == []


def test_renderer_section_shows_each_scene(tmp_path):
    steps = []
    context = ReportContext(out_dir=tmp_path, progress=lambda *a: steps.append(a))
    builder = renderer_section(scenes=("sphere", "no-such-scene"), size=(40, 30), n=16)
    section = builder.build(context)
    assert len(steps) == builder.steps == 2
    sheet = tmp_path / "renders" / "sphere" / "contact_sheet.png"
    assert sheet.stat().st_size > 0
    assert 'src="renders/sphere/contact_sheet.png"' in section.body
    assert "no-such-scene" in section.body and "Not rendered here" in section.body
    # The metrics shown are those of an independent comparison with the same settings.
    metrics = json.loads((tmp_path / "renders" / "sphere" / "metrics.json").read_text())
    again = compare("sphere", list(metrics["methods"]), 16, tmp_path / "again", size=(40, 30))
    assert metrics["methods"] == json.loads(json.dumps(again["methods"]))
    schlick = metrics["methods"]["schlick"]
    assert f"{schlick['max_abs_error']:.4g}" in section.body


def test_benchmark_section_is_labelled_with_the_machine(tmp_path):
    context = ReportContext(out_dir=tmp_path)
    section = benchmark_section(kernel_size=512, frame_size=(32, 24)).build(context)
    data = json.loads((tmp_path / "bench.json").read_text())
    assert data["kernels"]["machine"]["cpu"] in section.body
    assert "Quick run on" in section.body
    assert "bench.json" in context.data_files
    for record in data["kernels"]["methods"]:
        assert f"{100 * record['max_rel_error']:.3g} %" in section.body


@pytest.mark.parametrize("quick", [True])
def test_benchmark_section_title(tmp_path, quick):
    section = benchmark_section(quick=quick, kernel_size=256, frame_size=(16, 16)).build(
        ReportContext(out_dir=tmp_path)
    )
    assert section.title == "Benchmark (quick)"


def test_default_scenes_are_built_in(tmp_path, monkeypatch):
    from specshade.analysis.report_extras import COMPARISON_SCENES
    from specshade.bench.frames import DEFAULT_SCENES

    assert set(COMPARISON_SCENES) <= set(GENERATED_SCENES)
    assert set(DEFAULT_SCENES) <= set(GENERATED_SCENES)
    # Without the shared mesh folder (a user's machine) the teapot is still rendered.
    monkeypatch.setenv("SPECSHADE_MESHES", str(tmp_path / "absent"))
    section = renderer_section(scenes=("teapot",), size=(40, 30), n=16).build(
        ReportContext(out_dir=tmp_path / "report")
    )
    assert "Not rendered here" not in section.body
    assert (tmp_path / "report" / "renders" / "teapot" / "contact_sheet.png").stat().st_size > 0
