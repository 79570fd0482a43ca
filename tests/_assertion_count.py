"""A pytest plugin: a test case whose call ran no assertion fails.

Loaded from ``tests/conftest.py`` (``pytest_plugins``). During each test's call phase it
counts the checks the test ran:

* plain ``assert`` statements that passed. With the ini option
  ``enable_assertion_pass_hook = true`` each rewritten assert, on passing, asks pytest
  (``_pytest.assertion.rewrite._check_if_assertion_pass_impl``) whether to build its
  explanation for the ``pytest_assertion_pass`` hook. The plugin answers that question
  itself: it counts, and says no. Building the explanation (the repr of every operand, the
  ``pytest_assertrepr_compare`` diffs) costs about 40 us a passing assert and about 13 ms
  for one on an array of a few hundred floats: ``tests/test_lobes.py`` ran 3.6 times as
  long. With the ini option ``assertion_count_via_hook = true`` (``-o
  assertion_count_via_hook=true``) the plugin counts through the documented hook instead,
  at that cost (the fallback where a later pytest renames the function). Helper modules
  that hold asserts are registered for rewriting in ``tests/conftest.py`` (``test_*.py``
  modules and ``conftest.py`` are rewritten anyway);
* calls of the ``numpy.testing.assert_*`` functions;
* calls of ``pytest.raises``, ``pytest.warns`` and ``pytest.deprecated_call``.

A test that passes with none of them fails. A doctest counts as checking when one of its
examples has an expected output. A test that skips, fails or xfails is left as it is.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Generator
from pathlib import Path
from typing import Any

import pytest
from _pytest.assertion import rewrite
from _pytest.doctest import DoctestItem

NO_ASSERTION = (
    "ran no assertion: every test case must check something (a refused value is a "
    "pytest.raises case; a case that does not apply is not generated, or skips with its "
    "reason)"
)


class _Counter:
    """The checks counted in the running test's call phase."""

    def __init__(self, via_hook: bool) -> None:
        self.count = 0
        self.via_hook = via_hook


_counter_key = pytest.StashKey[_Counter]()

# One counter per configured session, the innermost last (pytester runs a session inside a
# test); the wrapped functions count on the innermost.
_active: list[_Counter] = []
# The original functions replaced by counting wrappers, to restore when the last session ends.
_originals: list[tuple[Any, str, Callable[..., Any]]] = []


def _counting(function: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(function)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        if _active:
            _active[-1].count += 1
        return function(*args, **kwargs)

    wrapper.__assertion_count_wrapped__ = True  # type: ignore[attr-defined]
    return wrapper


# What a rewritten assert calls when it passes, to ask whether to build its explanation for
# the pytest_assertion_pass hook (since pytest 5.0; None where a later pytest renames it).
_ASK = "_check_if_assertion_pass_impl"
_ask_hook: Callable[[], bool] | None = getattr(rewrite, _ASK, None)
_ask_hook = getattr(_ask_hook, "__wrapped__", _ask_hook)


def _passing_assert() -> bool:
    """Count a passing assert, and build no explanation (except for ``via_hook``)."""
    if _active and not _active[-1].via_hook:
        _active[-1].count += 1
        return False
    return _ask_hook() if _ask_hook is not None else False


_passing_assert.__wrapped__ = _ask_hook  # type: ignore[attr-defined]
_passing_assert.__assertion_count_wrapped__ = True  # type: ignore[attr-defined]


def _wrap_checks() -> None:
    import numpy.testing

    function = getattr(rewrite, _ASK, None)
    if function is not None and not getattr(function, "__assertion_count_wrapped__", False):
        _originals.append((rewrite, _ASK, function))
        setattr(rewrite, _ASK, _passing_assert)

    targets: list[tuple[Any, str]] = [
        (numpy.testing, name)
        for name in dir(numpy.testing)
        if name.startswith("assert_") and callable(getattr(numpy.testing, name))
    ]
    targets += [(pytest, "raises"), (pytest, "warns"), (pytest, "deprecated_call")]
    for owner, name in targets:
        function = getattr(owner, name)
        if getattr(function, "__assertion_count_wrapped__", False):
            continue
        _originals.append((owner, name, function))
        setattr(owner, name, _counting(function))


def _restore_checks() -> None:
    while _originals:
        owner, name, function = _originals.pop()
        setattr(owner, name, function)


def _drop_stale_rewritten_pycs(directory: Path) -> None:
    """Remove rewritten pycs compiled without the assertion pass hook.

    pytest keys its cached rewritten modules on the source alone, not on
    ``enable_assertion_pass_hook``: a pyc from a run without the hook would count none of
    its module's asserts. Such a pyc holds a rewritten assert (``_format_explanation``) but
    not the hook's check (``_check_if_assertion_pass_impl``).
    """
    for source in directory.rglob("*.py"):
        pyc = rewrite.get_cache_dir(source) / (source.name[:-3] + rewrite.PYC_TAIL)
        try:
            data = pyc.read_bytes()
        except OSError:
            continue
        if b"_format_explanation" in data and b"_check_if_assertion_pass_impl" not in data:
            try:
                pyc.unlink(missing_ok=True)
            except OSError:
                pass  # a read-only cache: the counts of that module's asserts stay missing


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addini(
        "assertion_count_via_hook",
        type="bool",
        default=False,
        help="_assertion_count: count passing asserts through the pytest_assertion_pass hook "
        "(builds every explanation: slower)",
    )


def pytest_configure(config: pytest.Config) -> None:
    if config.getoption("assertmode") != "rewrite":
        raise pytest.UsageError(
            "_assertion_count counts rewritten asserts: run without --assert=plain "
            "(or disable the plugin with -p no:_assertion_count)"
        )
    via_hook = config.getini("assertion_count_via_hook")
    if _ask_hook is None and not via_hook:
        raise pytest.UsageError(
            f"_assertion_count: this pytest has no {_ASK} to count passing asserts with: "
            "set the ini option assertion_count_via_hook = true"
        )
    if not config.getini("enable_assertion_pass_hook"):
        raise pytest.UsageError(
            "_assertion_count needs the ini option enable_assertion_pass_hook = true "
            "(or disable the plugin with -p no:_assertion_count)"
        )
    _drop_stale_rewritten_pycs(Path(__file__).parent)
    counter = _Counter(via_hook)
    config.stash[_counter_key] = counter
    _active.append(counter)
    _wrap_checks()


def pytest_unconfigure(config: pytest.Config) -> None:
    counter = config.stash.get(_counter_key, None)
    if counter is None:
        return
    if counter in _active:
        _active.remove(counter)
    if not _active:
        _restore_checks()


def pytest_assertion_pass(item: pytest.Item, lineno: int, orig: str, expl: str) -> None:
    counter = item.config.stash.get(_counter_key, None)
    if counter is not None and counter.via_hook:
        counter.count += 1


def _doctest_checks(item: DoctestItem) -> int:
    """The examples of a doctest that compare an output."""
    if item.dtest is None:
        return 0
    return sum(1 for example in item.dtest.examples if example.want.strip())


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item: pytest.Item) -> Generator[None, object, object]:
    counter = item.config.stash.get(_counter_key, None)
    if counter is None:
        return (yield)
    counter.count = 0
    result = yield
    # Reached only where the call passed: a failure, skip or xfail raised through the yield.
    checks = _doctest_checks(item) if isinstance(item, DoctestItem) else counter.count
    if checks == 0:
        pytest.fail(f"{item.nodeid} {NO_ASSERTION}", pytrace=False)
    return result
