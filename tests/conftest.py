"""Shared fixtures and functions of the specshade test suite.

Nothing here calls the code under test to make an expected value: references are written
from the formulas (float64 or mpmath), so a test compares two independent computations.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

import specshade
from specshade.fitting.families import FAMILIES

# Every test case must check something: _assertion_count fails one whose call ran no assertion.
pytest_plugins = ["_assertion_count", "_report_cache"]

# Helper modules the tests import: rewrite their asserts, so that the plugin counts them too
# (test_*.py modules and conftest.py are rewritten anyway).
pytest.register_assert_rewrite("chromium")

# Property tests: no deadline (a first fit or a numba compile takes a while), no example
# database written next to the sources, and few examples so the suite stays fast.
settings.register_profile(
    "specshade",
    deadline=None,
    database=None,
    max_examples=40,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile("specshade")

METHODS = tuple(specshade.method_names())


def slow_families(methods=METHODS) -> list:
    """``methods`` as parameters, the fitted families marked slow (their property tests fit
    on demand at every drawn exponent)."""
    return [pytest.param(m, marks=pytest.mark.slow) if m in FAMILIES else m for m in methods]


# The methods with a form whose n is a run-time argument (the exporters' uniform=True).
RUNTIME_N_METHODS = tuple(m for m in METHODS if specshade.get_method(m).runtime is not None)

# The values every public function must survive, alone and in every combination.
SPECIAL_VALUES = (-1.0, 0.0, 1.0, np.inf, -np.inf, np.nan)

# Exponents across the supported range, integral and not, inside and outside the tables.
EXPONENTS = (1.0, 2.0, 7.0, 37.5, 64.0, 255.0, 256.0, 1000.0)


def exponent_upper_bound(method: str) -> float:
    """The largest ``n`` a method accepts (the lookup table stops at 256)."""
    return specshade.get_method(method).n_range[1]


def exponents_for(method: str, exponents=EXPONENTS) -> tuple[float, ...]:
    """The exponents of ``exponents`` that ``method`` accepts."""
    return tuple(n for n in exponents if n <= exponent_upper_bound(method))


def special_value_arrays(length: int = 3) -> np.ndarray:
    """Every ordered combination of ``length`` special values, one per row."""
    return np.array(list(itertools.product(SPECIAL_VALUES, repeat=length)), dtype=np.float64)


def epicenter_low(n: float, epicenter: float = 0.6) -> float:
    """The epicenter's lower end $y_e^{1/n}$, written out here rather than imported."""
    return epicenter ** (1.0 / n)


def describe_failures(t, fast, exact, bad, limit: int = 8) -> str:
    """A pbrt-like failure message: input, fast value and exact value of the worst cases."""
    t = np.asarray(t).ravel()
    fast = np.asarray(fast).ravel()
    exact = np.asarray(exact).ravel()
    bad = np.asarray(bad).ravel()
    indices = np.flatnonzero(bad)[:limit]
    lines = [f"{bad.sum()} of {bad.size} values out of bounds:"]
    lines += [f"  t = {t[i]!r}: fast = {fast[i]!r}, exact = {exact[i]!r}" for i in indices]
    return "\n".join(lines)


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded generator: every random sweep is reproducible."""
    return np.random.default_rng(20240601)


@pytest.fixture(params=METHODS)
def method(request) -> str:
    """Each registered method in turn."""
    return request.param
