"""The formula primitives of ``specshade.forms`` against references written here: numpy's
float64 ``arccos`` and float32's own limits."""

from __future__ import annotations

import numpy as np
import pytest

from specshade.forms.primitives import arccos_cephes, interpolated_row, squaring_floor


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_arccos_cephes_is_arccos_to_a_few_float32_ulps_on_all_of_zero_to_one(dtype):
    x = np.concatenate([np.linspace(0.0, 1.0, 100001), [0.5, np.nextafter(0.5, 0.0)]])
    x = x.astype(dtype)
    angle = np.asarray(arccos_cephes(x, (1.0 - x.astype(np.float64)).astype(dtype)))
    reference = np.arccos(x.astype(np.float64))
    # Cephes' asinf: about 2 float32 ulps of the angle (pi/2 at most: ulp 1.2e-7).
    assert np.max(np.abs(angle - reference)) <= 3 * np.spacing(np.float32(np.pi / 2))
    assert angle[0] == pytest.approx(np.pi / 2, abs=2e-7) and angle[100000] == 0.0


def test_arccos_cephes_takes_the_caller_s_one_minus_x_above_one_half():
    # Near 1, 1 - x computed by the caller without cancellation decides the angle.
    x = np.float64(1.0 - 2.0**-40)
    angle = float(arccos_cephes(np.array([x]), np.array([2.0**-40]))[0])
    assert angle == pytest.approx(np.sqrt(2.0 * 2.0**-40), rel=1e-6)  # arccos(1 - e) ~ sqrt(2e)


@pytest.mark.parametrize("squarings", range(0, 11))
def test_the_squaring_floor_squared_j_times_is_float32_s_smallest_normal(squarings):
    floor = squaring_floor(squarings)
    assert 0.0 < floor < 1.0
    tiny = float(np.finfo(np.float32).tiny)  # 2^-126
    assert floor ** (2**squarings) == pytest.approx(tiny, rel=1e-12, abs=0.0)


@pytest.mark.parametrize("first_n", [1.0, 3.0])
def test_interpolated_row_is_numpy_s_linear_interpolation_of_each_column(first_n):
    rng = np.random.default_rng(7)
    table = rng.uniform(-5.0, 5.0, size=(6, 3)).astype(np.float32)
    table.flags.writeable = False
    exponents = first_n + np.arange(6, dtype=np.float64)
    n = np.concatenate([exponents, first_n + rng.uniform(0.0, 5.0, 40)]).astype(np.float32)
    row = interpolated_row(table, n, first_n)
    assert len(row) == 3
    for k in range(3):
        expected = np.interp(n.astype(np.float64), exponents, table[:, k].astype(np.float64))
        np.testing.assert_allclose(
            np.asarray(row[k], dtype=np.float64), expected, rtol=0, atol=4e-6
        )
