"""The HTML report: what it contains, the files beside it, progress, and bad directories."""

from __future__ import annotations

import json
import math
import re
from html.parser import HTMLParser

import pytest

from _report_cache import seed_report_cache
from specshade import method_names
from specshade.analysis.figures import FIGURES
from specshade.analysis.report import (
    REPORT_N,
    Section,
    SectionBuilder,
    write_report,
)
from specshade.fitting.family_tables import tabulated

pytestmark = pytest.mark.slow  # a whole report

CLAIM_IDS = [f"C{i}" for i in range(1, 11)]


class _PageParser(HTMLParser):
    """Collects image sources, link targets and the cells of the claims table."""

    def __init__(self):
        super().__init__()
        self.images, self.links, self.claim_rows = [], [], []
        self._in_claims = False
        self._row = None
        self._cell = None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "img":
            self.images.append(attrs["src"])
        elif tag == "a":
            self.links.append(attrs["href"])
        elif tag == "table" and attrs.get("class") == "claims":
            self._in_claims = True
        elif self._in_claims and tag == "tr":
            self._row = []
        elif self._in_claims and tag == "td":
            self._cell = []

    def handle_endtag(self, tag):
        if tag == "table":
            self._in_claims = False
        elif tag == "td" and self._cell is not None:
            self._row.append("".join(self._cell).strip())
            self._cell = None
        elif tag == "tr" and self._row:
            self.claim_rows.append(self._row)
            self._row = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def _extra_section(context) -> Section:
    context.advance("extra")
    return Section("extra", "An added section", "<p>added-section-marker</p>")


@pytest.fixture(scope="module")
def report(tmp_path_factory, report_fit_cache):
    out = tmp_path_factory.mktemp("report") / "nested" / "out"
    seed_report_cache(report_fit_cache, out)  # the fits, computed once per session
    calls = []
    index = write_report(
        out,
        progress=lambda *args: calls.append(args),
        extra_sections=[SectionBuilder("extra", 1, _extra_section)],
    )
    page = index.read_text(encoding="utf-8")
    parser = _PageParser()
    parser.feed(page)
    return {"out": out, "index": index, "page": page, "parser": parser, "calls": calls}


def test_writes_index_into_the_created_directory(report):
    assert report["index"] == report["out"] / "index.html"
    assert report["page"].startswith("<!DOCTYPE html>")
    assert "reconstruction" in report["page"]
    assert not [p for p in report["out"].iterdir() if p.name.endswith(".tmp")]


def test_claims_table_has_every_claim_with_the_json_verdicts(report):
    rows = report["parser"].claim_rows
    assert [row[0] for row in rows] == CLAIM_IDS
    claims = json.loads((report["out"] / "claims.json").read_text(encoding="utf-8"))
    assert [row[4] for row in rows] == [claim["verdict"] for claim in claims]
    assert all(len(row) == 6 and row[5] for row in rows)  # id, claim, paper, ours, verdict, detail


def test_every_referenced_file_exists(report):
    out = report["out"]
    images = report["parser"].images
    beyond = ["beyond_paper.png", "beyond_frontier.png", "beyond_pareto.png"]
    beyond += ["lossless_teapot.png", "lossless_spheres.png"]
    beyond += ["lossless_teapot_black.png", "lossless_spheres_black.png"]
    assert sorted(images) == sorted([spec.filename for spec in FIGURES] + beyond)
    for name in images:
        assert (out / name).stat().st_size > 5000, name
    for link in report["parser"].links:
        if not link.startswith("#"):
            assert (out / link).exists(), link
    assert {"claims.json", "methods.json", "lut_size.json"} <= set(report["parser"].links)


def test_methods_json_covers_every_method_and_exponent(report):
    records = json.loads((report["out"] / "methods.json").read_text(encoding="utf-8"))
    pairs = {(r["method"], int(r["n"])) for r in records}
    assert pairs == {(m, n) for m in method_names() for n in REPORT_N}
    schlick_2 = next(r for r in records if r["method"] == "schlick" and r["n"] == 2)
    low = math.sqrt(0.6)  # Schlick at n = 2: 1/(t(2-t)) - 1 peaks at the epicenter's edge
    assert schlick_2["max_rel_error"] == pytest.approx(1 / (low * (2 - low)) - 1, rel=1e-9)
    assert schlick_2["multiplications"] == 1 and schlick_2["divisions"] == 1


def test_page_shows_the_method_table_and_the_lut_analysis(report):
    page = report["page"]
    for name in method_names():
        assert f"<code>{name}</code>" in page
    assert re.search(r"n = 256</th>", page)
    assert "Lookup-table size" in page and "MiB" in page
    lut = json.loads((report["out"] / "lut_size.json").read_text(encoding="utf-8"))
    assert {r["interpolation"] for r in lut["requirements"]} == {"linear", "nearest"}


def test_progress_counts_up_to_its_total(report):
    calls = report["calls"]
    done = [d for _, d, _ in calls]
    assert done == list(range(1, len(calls) + 1))
    assert {t for _, _, t in calls} == {len(calls)}
    assert calls[-1][0] == "index.html"


def test_an_added_section_appears_before_the_data_files(report):
    page = report["page"]
    assert "added-section-marker" in page
    assert page.index("added-section-marker") < page.index('id="data"')


def test_a_file_as_out_dir_is_refused_clearly(tmp_path):
    existing = tmp_path / "a-file"
    existing.write_text("keep me")
    with pytest.raises(NotADirectoryError, match="a-file.*not a directory"):
        write_report(existing)
    assert existing.read_text() == "keep me"


def test_a_file_as_parent_is_refused_clearly(tmp_path):
    existing = tmp_path / "a-file"
    existing.write_text("keep me")
    with pytest.raises(OSError, match="a-file"):
        write_report(existing / "report")


def test_beyond_the_paper_section_states_the_shipped_fits(report):
    assert "Beyond the paper: fitted families" in report["page"]
    rows = json.loads((report["out"] / "beyond_paper.json").read_text(encoding="utf-8"))
    assert sorted({row["n"] for row in rows}) == [16, 64, 256, 1024]
    for row in rows:
        # Continuous and bounded by 1/255, four multiplications reach 0.35 % at worst over
        # n = 2..1024 (docs/measurements.md); five stay under half a step from n = 3.
        target = 0.0035 if row["criterion"] == "relative" else 0.5 / 255
        assert row["degree"] + row["squarings"] <= row["multiplications"]
        assert 0.0 <= row["error"] <= target
        fit = tabulated(
            "pow2-poly", row["n"], (row["degree"],), row["squarings"], row["criterion"]
        )
        assert row["error"] == fit.error
        assert row["spherical_gaussian_error"] > 0.0
    relative = [100 * row["error"] for row in rows if row["criterion"] == "relative"]
    assert (
        f"errs {min(relative):.3g} % to {max(relative):.3g} % on the epicenter" in report["page"]
    )


def test_beyond_the_paper_has_the_frontier_of_three_criteria_and_the_pareto_fronts(report):
    from specshade.analysis.frontier import FAMILY_GROUPS, FIGURES

    data = json.loads((report["out"] / "frontier.json").read_text(encoding="utf-8"))
    panels = data["panels"]
    assert sorted((p["criterion"], p["n"]) for p in panels) == sorted(
        (c, n) for c in ("relative", "absolute", "display") for n in (16, 64, 256, 1024)
    )
    # No point of a front is beaten on all three figures by another of the same budget.
    for front in data["pareto"]:
        points = front["front"]
        assert points
        for p in points:
            for q in points:
                if q is not p:
                    assert not all(q[k] <= p[k] for k in FIGURES) or all(
                        q[k] == p[k] for k in FIGURES
                    )
    assert (report["out"] / "beyond_pareto.png").stat().st_size > 0
    assert "The trade-off between the three figures" in report["page"]
    for panel in panels:
        methods = {row["method"] for row in panel["rows"]}
        expected = {group[1] for group in FAMILY_GROUPS}
        if panel["n"] > 256:
            expected.discard("lut")  # the lookup table stops at n = 256
        assert methods == expected
    assert (report["out"] / "cache" / "frontier.json").is_file()
    assert "Error against multiplications, every method" in report["page"]


def test_beyond_the_paper_pictures_at_the_lossless_budget(report):
    data = json.loads((report["out"] / "lossless.json").read_text(encoding="utf-8"))
    rows = data["pictures"]
    best_rows = [row for row in rows if row["lobe"] == "best per exponent"]
    assert sorted((row["scene"], row["worst_case"]) for row in best_rows) == [
        ("spheres", False),
        ("spheres", True),
        ("teapot", False),
        ("teapot", True),
    ]
    for row in best_rows:
        if not row["worst_case"]:
            assert row["share"] == 0.0 and row["pixels_off"] == 0
    (fixed,) = [row for row in rows if row["lobe"] != "best per exponent"]
    assert fixed["mesh_counts"][0] > 0 and fixed["mesh_counts"][1] == 0
    assert "Pictures at five multiplications" in report["page"]
    # The page calls the budget lossless on screen only where the worst case shows it.
    off = sum(row["pixels_off"] for row in best_rows if row["worst_case"])
    if off:
        assert f"There {off} pixels are off by more than one step" in report["page"]
        assert "not lossless on screen" in report["page"]
    else:
        assert "lossless on these pictures" in report["page"]
    for name in ("lossless_teapot_black.png", "lossless_spheres_black.png"):
        assert (report["out"] / name).stat().st_size > 0


def test_the_worst_case_sweep_names_each_criterions_lossless_budget(report):
    from specshade.analysis.lossless import lossless_budgets

    sweep = json.loads((report["out"] / "lossless.json").read_text(encoding="utf-8"))[
        "worst_case_sweep"
    ]
    assert {(r["scene"], r["criterion"], r["multiplications"]) for r in sweep} == {
        (s, c, m)
        for s in ("teapot", "spheres")
        for c in ("relative", "absolute", "display")
        for m in range(3, 9)
    }
    assert "The worst case at every budget" in report["page"]
    beyond = [row for row in sweep if not row["holds_bound"]]
    for row in sweep:
        assert row["holds_bound"] == all(lobe["holds_bound"] for lobe in row["lobes"])
    # Three multiplications cannot hold 1/255 at n = 16 (t^16 needs four squarings).
    assert any(r["criterion"] == "relative" and r["multiplications"] == 3 for r in beyond)
    assert "the bound lifted" in report["page"]
    for criterion, m in lossless_budgets(sweep).items():
        words = f"<code>{criterion}</code>: " + (
            f"from {m} multiplications" if m is not None else "at no budget up to 8"
        )
        assert words in report["page"]


def test_beyond_the_paper_measures_the_drivers_pow(report):
    from specshade.gl import gl_available

    result = json.loads((report["out"] / "driver_pow.json").read_text(encoding="utf-8"))
    assert [row["n"] for row in result["rows"]] == [16, 64, 256, 1000]
    available, renderer = gl_available()
    if available:
        assert result["renderer"] == renderer
        assert f"Driver measured: <code>{renderer}</code>" in report["page"]
        for row in result["rows"]:
            assert row["driver"] > row["numpy_pow"]
            for formula in row["formulas"]:
                assert formula["closer"] == (formula["float32_error"] < row["driver"])
    else:
        assert result["renderer"] is None
        assert "No OpenGL context could be made here" in report["page"]
