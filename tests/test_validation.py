"""Argument checks shared by the public functions (:mod:`specshade._validation`)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SPECIAL_VALUES
from specshade._validation import (
    N_MAX,
    N_MIN,
    as_cosine_array,
    clamp_cosine,
    validate_epicenter,
    validate_exponent,
)
from specshade.forms.primitives import check_integer_option, check_positive_float


class TestValidateExponent:
    @pytest.mark.parametrize(
        "n", [1, 1.0, 64, 37.5, 1024, np.float32(8.0), np.int64(3), np.array(5.0), np.uint8(9)]
    )
    def test_accepts_real_scalars_in_range(self, n):
        value = validate_exponent(n)
        assert type(value) is float
        assert value == float(np.asarray(n))

    @pytest.mark.parametrize("n", [0.5, 0.999999, 1024.0001, 2048, -1, 0, -np.inf, np.inf, np.nan])
    def test_refuses_out_of_range_naming_value_and_range(self, n):
        with pytest.raises(ValueError) as error:
            validate_exponent(n)
        message = str(error.value)
        assert repr(n) in message
        assert "[1, 1024]" in message

    @pytest.mark.parametrize("n", [True, False, np.bool_(True), "64", None, [64], 3 + 0j])
    def test_refuses_non_real(self, n):
        with pytest.raises(ValueError, match=r"not a real number"):
            validate_exponent(n)

    @pytest.mark.parametrize("n", [np.array([64.0]), np.ones((2, 2)), np.array("64")])
    def test_refuses_arrays(self, n):
        with pytest.raises(ValueError, match=r"real scalar"):
            validate_exponent(n)

    def test_custom_range_is_named(self):
        with pytest.raises(ValueError, match=r"\[1, 256\]"):
            validate_exponent(300, 1, 256)
        assert validate_exponent(256, 1, 256) == 256.0

    def test_bounds(self):
        assert (N_MIN, N_MAX) == (1.0, 1024.0)

    @pytest.mark.parametrize("n", SPECIAL_VALUES)
    def test_special_values(self, n):
        if n == 1.0:
            assert validate_exponent(n) == 1.0
        else:
            with pytest.raises(ValueError):
                validate_exponent(n)


class TestValidateEpicenter:
    @pytest.mark.parametrize(
        "value", [0.6, 0.5, 1e-9, 1e-10, 0.999999, 1 - 2**-53, np.float64(0.3), np.float32(0.25)]
    )
    def test_accepts_the_documented_interval(self, value):
        assert validate_epicenter(value) == float(value)

    @pytest.mark.parametrize(
        "value",
        [
            0.0,
            -0.0,
            5e-324,
            1e-300,
            9.9e-11,
            1.0,
            -0.1,
            1.5,
            np.nan,
            np.inf,
            -np.inf,
            10**400,
            -(10**400),
        ],
    )
    def test_refuses_outside(self, value):
        with pytest.raises(ValueError, match=r"epicenter = .* is outside \[1e-10, 1\)"):
            validate_epicenter(value)

    @pytest.mark.parametrize("value", [True, "0.6", None, np.array([0.6])])
    def test_refuses_non_real(self, value):
        with pytest.raises(ValueError, match=r"not a real number"):
            validate_epicenter(value)


class TestAsCosineArray:
    @pytest.mark.parametrize("dtype", [np.float32, np.float64])
    def test_floats_keep_their_dtype_without_copy(self, dtype):
        t = np.linspace(0, 1, 5, dtype=dtype)
        array, out_dtype, scalar = as_cosine_array(t)
        assert array.dtype == dtype and out_dtype == dtype and not scalar
        assert np.shares_memory(array, t)

    def test_float16_is_computed_in_float32(self):
        array, out_dtype, _ = as_cosine_array(np.array([0.5], dtype=np.float16))
        assert array.dtype == np.float32 and out_dtype == np.float16

    @pytest.mark.parametrize(
        "t", [np.array([0, 1], dtype=np.int32), np.array([True, False]), [0, 1], 1, 0.5]
    )
    def test_other_reals_become_float64(self, t):
        array, out_dtype, _ = as_cosine_array(t)
        assert array.dtype == np.float64 and out_dtype == np.float64

    def test_longdouble_becomes_float64(self):
        array, out_dtype, _ = as_cosine_array(np.array([0.5], dtype=np.longdouble))
        assert out_dtype == np.float64 and array.dtype == np.float64

    @pytest.mark.parametrize("t", [0.5, np.float32(0.5), np.array(0.5)])
    def test_scalars_are_flagged(self, t):
        assert as_cosine_array(t)[2] is True

    def test_refuses_complex(self):
        with pytest.raises(ValueError, match=r"complex"):
            as_cosine_array(np.array([0.5 + 1j]))

    def test_refuses_non_numbers(self):
        with pytest.raises(ValueError, match=r"real number"):
            as_cosine_array(np.array(["a", "b"]))

    def test_object_arrays_of_numbers_are_converted(self):
        array, out_dtype, _ = as_cosine_array(np.array([0.5, 1], dtype=object))
        assert out_dtype == np.float64
        np.testing.assert_array_equal(array, [0.5, 1.0])


class TestClampCosine:
    def test_special_values(self):
        t = np.array([-1.0, 0.0, 1.0, np.inf, -np.inf, np.nan, 0.25, 2.0, -0.0])
        np.testing.assert_array_equal(
            clamp_cosine(t), [0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.25, 1.0, 0.0]
        )

    @pytest.mark.parametrize("dtype", [np.float32, np.float64])
    def test_keeps_dtype(self, dtype):
        assert clamp_cosine(np.array([0.5, np.nan], dtype=dtype)).dtype == dtype


class TestOptionChecks:
    def test_integer_option(self):
        assert check_integer_option("terms", 3, 2, 12) == 3
        assert check_integer_option("terms", 3.0, 2, 12) == 3
        assert check_integer_option("terms", np.int64(4), 2, 12) == 4
        for bad in (1, 13, 2.5, True, "3", None, np.nan):
            with pytest.raises(ValueError, match=r"terms"):
                check_integer_option("terms", bad, 2, 12)

    def test_positive_float_option(self):
        assert check_positive_float("a", 2) == 2.0
        assert check_positive_float("cutoff", 0.5, 0.0, 0.5) == 0.5
        for bad in (0.0, -1.0, np.inf, np.nan, True, "x", None):
            with pytest.raises(ValueError, match=r"option a = "):
                check_positive_float("a", bad)
        with pytest.raises(ValueError, match=r"\(0, 0.5\]"):
            check_positive_float("cutoff", 0.6, 0.0, 0.5)


class TestHugeAndOddNumbers:
    """Integers too large for a float are out of range (``ValueError``), never
    ``OverflowError``, and messages stay short."""

    @pytest.mark.parametrize(
        "n",
        [10**400, -(10**400), 10**5000, 2**1024],
        ids=["10**400", "-10**400", "10**5000", "2**1024"],
    )
    def test_exponent(self, n):
        with pytest.raises(ValueError, match=r"integer of about \d+ digits is outside") as error:
            validate_exponent(n)
        assert len(str(error.value)) < 120

    def test_complex_zero_dimensional_array(self):
        with pytest.raises(ValueError, match=r"not a real number"):
            validate_exponent(np.array(2 + 0j))

    @pytest.mark.parametrize(
        "value", [10**400, -(10**400), 10**5000], ids=["10**400", "-10**400", "10**5000"]
    )
    def test_options(self, value):
        with pytest.raises(ValueError, match=r"option a = .*integer of about"):
            check_positive_float("a", value)
        with pytest.raises(ValueError, match=r"option terms = .*integer of about"):
            check_integer_option("terms", value, 2, 12)

    @pytest.mark.parametrize("value", ["0.5", b"1", np.bool_(True), np.array(0.5), [0.5]])
    def test_real_options_refuse_what_is_not_a_number(self, value):
        with pytest.raises(ValueError, match=r"option a = .* must be a real number in \(0, "):
            check_positive_float("a", value)

    def test_integer_options_take_integral_numpy_floats(self):
        assert check_integer_option("terms", np.float32(4.0), 2, 12) == 4
        for bad in (np.float32(4.5), np.bool_(True), np.inf, "4"):
            with pytest.raises(ValueError, match=r"option terms = .* must be an integer in"):
                check_integer_option("terms", bad, 2, 12)


class TestCosineDtypes:
    @pytest.mark.parametrize("kind", ["f4", "f8"])
    def test_byte_order_is_kept_out_of_the_dtype(self, kind):
        t = np.array([0.25, 0.5], dtype=">" + kind)
        array, out_dtype, _ = as_cosine_array(t)
        assert out_dtype == np.dtype(kind) and out_dtype.isnative and array.dtype.isnative
        np.testing.assert_array_equal(array, [0.25, 0.5])

    def test_big_endian_float16(self):
        array, out_dtype, _ = as_cosine_array(np.array([0.5], dtype=">f2"))
        assert array.dtype == np.float32 and out_dtype == np.float16 and out_dtype.isnative

    @pytest.mark.parametrize(
        "t, what",
        [
            (None, "got NoneType"),
            ("0.5", "got str"),
            (b"1", "got bytes"),
            (np.datetime64("2020"), "got datetime64"),
            (object(), "got object"),
            (np.array(["a"]), "of strings"),
            (np.array([1], dtype="m8[s]"), "of timedeltas"),
            ([0.5, None], "one a NoneType"),
            (np.zeros(2, dtype=[("a", "f4")]), "dtype"),
        ],
    )
    def test_refuses_what_is_not_real_naming_it(self, t, what):
        with pytest.raises(ValueError, match=r"t must be a real number") as error:
            as_cosine_array(t)
        assert what in str(error.value)

    def test_refuses_masked_arrays(self):
        with pytest.raises(ValueError, match=r"masked array"):
            as_cosine_array(np.ma.masked_array([0.5], mask=[True]))

    def test_huge_integers_in_object_arrays_become_infinities(self):
        array, out_dtype, _ = as_cosine_array([1, 10**400, -(10**400)])
        assert out_dtype == np.float64
        np.testing.assert_array_equal(array, [1.0, np.inf, -np.inf])
