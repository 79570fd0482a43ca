"""Fits on demand kept on disk (:mod:`specshade.fitting.fit_files`): a second process reads
what the first one fitted, and a file that does not check out is never believed."""

from __future__ import annotations

import json
import os

import pytest

from specshade.fitting import families, family_tables, fit_files
from specshade.fitting.families import fit_family
from specshade.fitting.family_tables import fitted_family

# A quick fit on demand (not shipped: n is not an integer).
CASE = ("pow2-poly", 37.5, (1,), 2, "absolute")


@pytest.fixture
def folder(tmp_path, monkeypatch):
    monkeypatch.setenv("SPECSHADE_CACHE_DIR", str(tmp_path / "cache"))
    families._fit_cached.cache_clear()
    yield tmp_path / "cache" / "fits"
    families._fit_cached.cache_clear()


def _fit():
    family, n, degrees, squarings, criterion = CASE
    return fit_family(family, n, degrees, squarings, criterion)


def _refuse_to_fit(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("fitted again instead of reading the kept fit")

    monkeypatch.setattr(families, "fit_from_starts", refuse)


def test_a_fit_is_kept_and_read_back_by_the_next_process(folder, monkeypatch):
    fresh = _fit()
    files = list(folder.glob("*.json"))
    assert len(files) == 1
    record = json.loads(files[0].read_text(encoding="utf-8"))
    assert record["coefficients"] == list(fresh.coefficients)
    assert fits_case_names(record) == ["fit_family", repr(CASE[:4])[:-1]]
    families._fit_cached.cache_clear()  # as a new process would start
    _refuse_to_fit(monkeypatch)
    assert _fit() == fresh


def fits_case_names(record) -> list:
    kind, fingerprint, arguments = json.loads(record["case"])
    assert fingerprint == fit_files.fits_fingerprint() and len(fingerprint) == 64
    return [kind, arguments[: len(repr(CASE[:4])) - 1]]


def test_a_fit_between_shipped_rows_is_kept_too(folder, monkeypatch):
    first = fitted_family("pow2-poly", 37.5, (3,), 1, "relative")
    kinds = {json.loads(json.loads(p.read_text())["case"])[0] for p in folder.glob("*.json")}
    assert kinds == {"fit_family", "fit_from_row"}
    families._fit_cached.cache_clear()
    family_tables._fit_from_row.cache_clear()
    _refuse_to_fit(monkeypatch)
    monkeypatch.setattr(family_tables, "fit_from_starts", families.fit_from_starts)
    assert fitted_family("pow2-poly", 37.5, (3,), 1, "relative") == first


@pytest.mark.parametrize(
    "spoil",
    [
        lambda record: "{ not json",
        lambda record: json.dumps({**record, "case": record["case"].replace("37.5", "38.5")}),
        lambda record: json.dumps({**record, "coefficients": record["coefficients"][:-1]}),
        lambda record: json.dumps({**record, "coefficients": [None] * 1}),
        lambda record: json.dumps({**record, "error": -1.0}),
        lambda record: json.dumps({**record, "cut": "0.5"}),
        lambda record: json.dumps({**record, "bound": 0.0}),
        lambda record: json.dumps({**record, "absolute_error": True}),
        lambda record: json.dumps([record]),
        lambda record: json.dumps({k: v for k, v in record.items() if k != "least_bound"}),
        lambda record: json.dumps(record).replace(str(record["error"]), "NaN"),
    ],
    ids=[
        "not-json",
        "other-case",
        "short",
        "null-coefficient",
        "negative-error",
        "text-cut",
        "zero-bound",
        "boolean",
        "not-an-object",
        "missing-field",
        "nan-error",
    ],
)
def test_a_file_that_does_not_check_out_is_fitted_again_and_replaced(folder, spoil):
    fresh = _fit()
    (path,) = folder.glob("*.json")
    record = json.loads(path.read_text(encoding="utf-8"))
    path.write_text(spoil(record), encoding="utf-8")
    families._fit_cached.cache_clear()
    again = _fit()
    assert again.coefficients == fresh.coefficients and again.error == fresh.error
    assert json.loads(path.read_text(encoding="utf-8")) == record  # written anew


@pytest.mark.parametrize("kind", ["folder", "fifo", "link"])
def test_something_else_at_a_fits_path_is_left_alone(folder, kind, tmp_path):
    fresh = _fit()
    (path,) = folder.glob("*.json")
    path.unlink()
    if kind == "folder":
        path.mkdir()
    elif kind == "fifo":
        os.mkfifo(path)
    else:
        target = tmp_path / "elsewhere.json"
        target.write_text(json.dumps({"case": "x"}), encoding="utf-8")
        path.symlink_to(target)
    families._fit_cached.cache_clear()
    again = _fit()
    assert again.coefficients == fresh.coefficients
    assert path.is_symlink() if kind == "link" else not path.is_file()
    if kind == "link":
        assert json.loads((tmp_path / "elsewhere.json").read_text()) == {"case": "x"}


def test_no_disk_cache_where_it_is_off_or_cannot_be_written(tmp_path, monkeypatch):
    monkeypatch.setenv("SPECSHADE_CACHE_DIR", "")
    families._fit_cached.cache_clear()
    assert fit_files.fit_folder() is None
    fresh = _fit()
    blocker = tmp_path / "file"
    blocker.write_text("", encoding="utf-8")
    monkeypatch.setenv("SPECSHADE_CACHE_DIR", str(blocker))  # a file where a folder must be
    families._fit_cached.cache_clear()
    assert _fit() == fresh
    assert blocker.read_text(encoding="utf-8") == ""
    families._fit_cached.cache_clear()


def test_the_folder_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.delenv("SPECSHADE_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert fit_files.fit_folder() == tmp_path / "specshade" / "fits"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert fit_files.fit_folder().parts[-3:] == (".cache", "specshade", "fits")


def test_every_bound_far_out_of_reach_gives_one_fit(folder, monkeypatch):
    """A bound under half of what the form's absolute fit meets cannot be held: each such
    bound gives the fit that holds the smallest bound the form meets, fitted once."""
    family, n, degrees, squarings = "pow2-poly", 37.5, (1,), 2
    absolute = fit_family(family, n, degrees, squarings, "absolute")
    first = fit_family(family, n, degrees, squarings, "relative", bound=1e-7)
    assert first.least_bound == pytest.approx(absolute.error, rel=1e-9)
    assert first.bound == pytest.approx(families.BOUND_SLACK * first.least_bound, rel=1e-12)
    _refuse_to_fit(monkeypatch)
    for bound in (5e-324, 1e-300, 1e-17, 0.4 * absolute.error):
        assert fit_family(family, n, degrees, squarings, "relative", bound=bound) == first
