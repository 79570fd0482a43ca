"""The report's cached fits, computed once per test session and shared by every worker.

The report keeps the fits behind its "beyond the paper" section in ``cache/`` beside
``index.html`` (:mod:`specshade.analysis.measure_cache`), stamped with a fingerprint of the
code. The tests that build a whole report (``test_report``, the installed copy of
``test_install``) start from one computation of those fits, made here by the functions that
the report itself calls, with the report's own arguments; each xdist worker waits on a file
lock for the first one to finish. What the report does with a cache it did not make (a
fingerprint that differs, entries that fail) is tested in ``test_beyond_paper``.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from filelock import FileLock

from specshade.analysis.beyond_paper import CACHE_FOLDER
from specshade.analysis.driver_pow import driver_comparison
from specshade.analysis.frontier import frontier_grid, pareto_fronts
from specshade.analysis.lossless import worst_case_sweep

_DONE = "complete"


@pytest.fixture(scope="session")
def report_fit_cache(tmp_path_factory, worker_id) -> Path:
    """A folder holding ``frontier.json``, ``sweep.json`` and ``driver_pow.json`` as a
    report writes them."""
    root = tmp_path_factory.getbasetemp()
    if worker_id != "master":  # the workers' folders share one parent
        root = root.parent
    folder = root / "report-fit-cache"
    with FileLock(str(folder) + ".lock"):
        if not (folder / _DONE).exists():
            folder.mkdir(exist_ok=True)
            frontier_grid(cache=folder / "frontier.json")
            pareto_fronts(cache=folder / "frontier.json")
            worst_case_sweep(cache=folder / "sweep.json")
            driver_comparison(cache=folder / "driver_pow.json")
            (folder / _DONE).write_text("", encoding="utf-8")
    return folder


def seed_report_cache(fit_cache: Path, report_folder: Path) -> None:
    """Copy the shared fits into ``report_folder/cache``, where a report build reads them."""
    target = report_folder / CACHE_FOLDER
    target.mkdir(parents=True, exist_ok=True)
    for path in fit_cache.glob("*.json"):
        shutil.copy2(path, target / path.name)
