"""The ``_assertion_count`` plugin: a test whose call ran no assertion fails, one that checks
something (an assert, a numpy.testing function, pytest.raises or pytest.warns) passes, and a
skipped one is left skipped."""

from __future__ import annotations

import pytest

pytest_plugins = ["pytester"]

CASES = '''
import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose


def test_nothing():
    value = 1 + 1


def test_assert():
    assert 1 + 1 == 2


def test_numpy_testing_attribute():
    np.testing.assert_array_equal(np.arange(3), [0, 1, 2])


def test_numpy_testing_imported():
    assert_allclose(0.1 + 0.2, 0.3)


def test_raises():
    with pytest.raises(ZeroDivisionError):
        1 / 0


def test_warns():
    with pytest.warns(UserWarning, match="careful"):
        warnings.warn("careful", UserWarning)


def test_skipped():
    pytest.skip("does not apply here")


@pytest.mark.skip(reason="does not apply here either")
def test_marked_skip():
    pass


def test_early_return():
    for value in (1, 2):
        try:
            if value == 1:
                raise ValueError(value)
        except ValueError:
            return
        assert value == 2


def test_failing_assert():
    assert 1 + 1 == 3


def _checked(value):
    assert value > 0
    return value


def test_assert_in_a_helper():
    _checked(2)


def doctest_with_output():
    """
    >>> 1 + 1
    2
    """


def doctest_without_output():
    """
    >>> value = 1 + 1
    """
'''


@pytest.fixture(params=[False, True], ids=["counting", "via-hook"])
def outcome(pytester: pytest.Pytester, request) -> pytest.RunResult:
    """The cases above, run in a fresh session with the plugin: counting passing asserts
    itself, and through the pytest_assertion_pass hook."""
    pytester.makepyprojecttoml(
        "[tool.pytest.ini_options]\n"
        "enable_assertion_pass_hook = true\n"
        f"assertion_count_via_hook = {str(request.param).lower()}\n"
        'addopts = "--doctest-modules -p no:cacheprovider"\n'
    )
    pytester.makeconftest('pytest_plugins = ["_assertion_count"]\n')
    pytester.makepyfile(test_cases=CASES)
    return pytester.runpytest("-rA")


def summary(outcome: pytest.RunResult, word: str, case: str) -> list[str]:
    """The short summary's lines (``-rA``) of one case with one outcome."""
    head = f"{word} {case}"
    return [line for line in outcome.stdout.lines if line == head or line.startswith(head + " ")]


def test_a_test_without_assertion_fails(outcome: pytest.RunResult) -> None:
    message = (
        "test_cases.py::test_nothing ran no assertion: every test case must check "
        "something (a refused value is a pytest.raises case; a case that does not apply "
        "is not generated, or skips with its reason)"
    )
    assert message in outcome.stdout.lines
    assert summary(outcome, "FAILED", "test_cases.py::test_nothing")


def test_an_early_return_before_any_assert_fails(outcome: pytest.RunResult) -> None:
    assert any(
        line.startswith("test_cases.py::test_early_return ran no assertion")
        for line in outcome.stdout.lines
    )
    assert summary(outcome, "FAILED", "test_cases.py::test_early_return")


@pytest.mark.parametrize(
    "case",
    [
        "test_assert",
        "test_numpy_testing_attribute",
        "test_numpy_testing_imported",
        "test_raises",
        "test_warns",
        "test_assert_in_a_helper",
        "test_cases.doctest_with_output",
    ],
)
def test_a_test_that_checks_passes(outcome: pytest.RunResult, case: str) -> None:
    assert summary(outcome, "PASSED", f"test_cases.py::{case}") == [
        f"PASSED test_cases.py::{case}"
    ]


def test_a_skipped_test_is_fine(outcome: pytest.RunResult) -> None:
    skipped = [line for line in outcome.stdout.lines if line.startswith("SKIPPED [1] test_")]
    assert len(skipped) == 2
    assert skipped[0].endswith(": does not apply here")
    assert skipped[1].endswith(": does not apply here either")


def test_a_failing_assert_fails_as_itself(outcome: pytest.RunResult) -> None:
    assert summary(outcome, "FAILED", "test_cases.py::test_failing_assert") == [
        "FAILED test_cases.py::test_failing_assert - assert (1 + 1) == 3"
    ]


def test_a_doctest_without_expected_output_fails(outcome: pytest.RunResult) -> None:
    assert any(
        line.startswith("test_cases.py::test_cases.doctest_without_output ran no assertion")
        for line in outcome.stdout.lines
    )
    assert summary(outcome, "FAILED", "test_cases.py::test_cases.doctest_without_output")


def test_the_counts_add_up(outcome: pytest.RunResult) -> None:
    assert outcome.parseoutcomes() == {"passed": 7, "failed": 4, "skipped": 2}
    assert outcome.ret == pytest.ExitCode.TESTS_FAILED


def test_the_plugin_refuses_to_run_without_the_hook(pytester: pytest.Pytester) -> None:
    pytester.makeconftest('pytest_plugins = ["_assertion_count"]\n')
    pytester.makepyfile(test_cases="def test_assert():\n    assert True\n")
    result = pytester.runpytest("-p", "no:cacheprovider")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert any(
        "needs the ini option enable_assertion_pass_hook = true" in line
        for line in result.stderr.lines
    )
