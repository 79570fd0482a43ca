"""The registry of methods and the dispatcher :func:`specshade.specular`.

Colour-science style: for every method, the same result for any array shape and survival of
every combination of {-1, 0, 1, +inf, -inf, nan}; plus the argument checks (names, options,
exponents, backends) and the dtype contract.
"""

from __future__ import annotations

import numpy as np
import pytest

import specshade
from conftest import METHODS as ALL_METHODS
from conftest import SPECIAL_VALUES, exponents_for, special_value_arrays
from specshade import LobeMethod, canonical_name, get_method, method_names, specular
from specshade.lobes import METHODS, prepare

BACKENDS = ("numpy", "numba")
# The peak of a method with explicit options: 1 up to the rounding of its constants.
PEAK_TOLERANCE = 1e-12
SHAPE_EXPONENTS = (1.0, 37.5, 256.0)


class TestRegistry:
    def test_every_method_is_listed_once(self):
        names = method_names()
        assert len(names) == len(set(names)) == 14
        assert set(names) == {
            "exact",
            "taylor",
            "chebyshev",
            "lyon",
            "power-angle",
            "lut",
            "schlick",
            "kuijk-blake",
            "scaled-schlick",
            "pow2-schlick",
            "pow2-linear",
            "pow2-poly",
            "pow2-rational",
            "spherical-gaussian",
        }
        assert list(METHODS) == names

    def test_records_describe_their_method(self, method):
        record = get_method(method)
        assert isinstance(record, LobeMethod)
        assert record.name == method
        for text in (record.formula, record.reference, record.description):
            assert isinstance(text, str) and text
        assert isinstance(record.monotonic, bool)
        assert isinstance(record.options, dict)
        low, high = record.n_range
        assert low == 1.0 and high in (256.0, 1024.0)

    def test_promised_monotonicity(self):
        not_monotonic = {name for name in method_names() if not get_method(name).monotonic}
        assert not_monotonic == {"taylor", "chebyshev"}

    def test_free_parameters(self):
        free = {name: get_method(name).free_parameter for name in method_names()}
        assert free["scaled-schlick"] == "a"
        assert free["pow2-schlick"] == free["pow2-linear"] == "k"
        assert free["pow2-poly"] == free["pow2-rational"] == "coefficients"
        assert free["spherical-gaussian"] == "rate"
        assert {name for name, p in free.items() if p} == {
            "scaled-schlick",
            "pow2-schlick",
            "pow2-linear",
            "pow2-poly",
            "pow2-rational",
            "spherical-gaussian",
        }

    @pytest.mark.parametrize(
        "spelling, name",
        [
            ("Pow2_Schlick", "pow2-schlick"),
            ("POW2 SCHLICK", "pow2-schlick"),
            ("pow2schlick", "pow2-schlick"),
            ("  pow2--schlick ", "pow2-schlick"),
            ("Kuijk_Blake", "kuijk-blake"),
            ("KuijkBlake", "kuijk-blake"),
            ("power_angle", "power-angle"),
            ("Scaled.Schlick", "scaled-schlick"),
            ("LUT", "lut"),
            ("Exact", "exact"),
            ("pow", "exact"),
            ("blinn", "exact"),
            ("Formula3", "scaled-schlick"),
            ("formula-4", "pow2-schlick"),
        ],
    )
    def test_names_ignore_case_and_separators(self, spelling, name):
        assert canonical_name(spelling) == name
        assert get_method(spelling).name == name

    def test_every_canonical_name_maps_to_itself(self, method):
        assert canonical_name(method) == method
        assert canonical_name(method.upper().replace("-", "_")) == method

    def test_spellings_give_the_same_lobe(self):
        t = np.linspace(0, 1, 101)
        np.testing.assert_array_equal(
            specular(t, 64, "Pow2_Schlick"), specular(t, 64, "pow2-schlick")
        )

    @pytest.mark.parametrize("bad", ["phong", "", "schlick2", "pow2-schlik"])
    def test_unknown_method_lists_the_valid_names(self, bad):
        with pytest.raises(ValueError) as error:
            specular(0.5, 8, method=bad)
        message = str(error.value)
        assert repr(bad) in message
        for name in method_names():
            assert name in message

    @pytest.mark.parametrize("bad", [None, 3, ["exact"]])
    def test_method_must_be_a_string(self, bad):
        with pytest.raises(ValueError, match="method must be a string") as error:
            get_method(bad)
        assert "pow2-schlick" in str(error.value)


class TestOptions:
    def test_unknown_option_is_refused_naming_the_accepted_ones(self):
        with pytest.raises(ValueError) as error:
            specular(0.5, 8, method="pow2-schlick", degree=3)
        message = str(error.value)
        assert "degree" in message and "squarings" in message and "target_error" in message

    def test_methods_without_options_say_so(self):
        with pytest.raises(ValueError, match=r"accepted options: none"):
            specular(0.5, 8, method="schlick", k=2)

    @pytest.mark.parametrize(
        "method, options",
        [
            ("taylor", {"terms": 1}),
            ("taylor", {"terms": 13}),
            ("taylor", {"terms": 2.5}),
            ("taylor", {"terms": True}),
            ("chebyshev", {"degree": 0}),
            ("chebyshev", {"degree": 17}),
            ("chebyshev", {"cutoff": 0.0}),
            ("chebyshev", {"cutoff": 0.6}),
            ("chebyshev", {"cutoff": np.nan}),
            ("lyon", {"squarings": -1}),
            ("lyon", {"squarings": 11}),
            ("lyon", {"squarings": "2"}),
            ("power-angle", {"squarings": 11}),
            ("power-angle", {"squarings": -1}),
            ("power-angle", {"k": 2}),
            ("power-angle", {"squarings": 1.5}),
            ("power-angle", {"squarings": True}),
            ("lut", {"samples": 1}),
            ("lut", {"samples": (1 << 20) + 1}),
            ("lut", {"interpolation": "cubic"}),
            ("kuijk-blake", {"constants": "swapped"}),
            ("scaled-schlick", {"a": 0.0}),
            ("scaled-schlick", {"a": -3.0}),
            ("scaled-schlick", {"a": np.inf}),
            ("scaled-schlick", {"a": "x"}),
            ("scaled-schlick", {"epicenter": 0.0}),
            ("scaled-schlick", {"epicenter": 1.0}),
            ("scaled-schlick", {"epicenter": np.nan}),
            ("pow2-schlick", {"squarings": -1}),
            ("pow2-schlick", {"squarings": 11}),
            ("pow2-schlick", {"squarings": 1.5}),
            ("pow2-schlick", {"k": 2.0}),  # k is fitted for one j: it needs squarings
            ("pow2-schlick", {"squarings": 2, "k": 0.0}),
            ("pow2-schlick", {"target_error": 0.0}),
            ("pow2-schlick", {"target_error": 1.5}),
            ("pow2-schlick", {"max_squarings": 11}),
            ("pow2-schlick", {"max_squarings": -1}),
            ("pow2-linear", {"squarings": 11}),
            ("pow2-linear", {"squarings": 3, "k": -1.0}),
            ("pow2-linear", {"epicenter": 2.0}),
            ("pow2-schlick", {"squarings": [1]}),  # not hashable
        ],
    )
    def test_bad_option_values_raise_value_error(self, method, options):
        with pytest.raises(ValueError):
            specular(np.linspace(0, 1, 5), 16, method=method, **options)

    @pytest.mark.parametrize(
        "method, options",
        [
            ("taylor", {"terms": 2}),
            ("taylor", {"terms": 12.0}),
            ("chebyshev", {"degree": 1, "cutoff": 0.5}),
            ("lyon", {"squarings": 0}),
            ("power-angle", {"squarings": 0}),
            ("power-angle", {"squarings": 10}),
            ("lut", {"samples": 2, "interpolation": "nearest"}),
            ("kuijk-blake", {"constants": "printed"}),
            ("scaled-schlick", {"a": 20.0}),
            ("pow2-schlick", {"squarings": 10}),
            ("pow2-schlick", {"squarings": 2.0, "k": 4.0}),
            ("pow2-linear", {"max_squarings": 0}),
        ],
    )
    def test_good_option_values_are_accepted(self, method, options):
        y = specular(np.linspace(0, 1, 5), 16, method=method, **options)
        assert np.all((y >= 0) & (y <= 1))
        assert y[-1] == pytest.approx(1.0, abs=PEAK_TOLERANCE)

    def test_defaults_match_the_records(self):
        assert get_method("taylor").options == {"terms": 3}
        assert get_method("lyon").options == {"squarings": 2}
        assert get_method("lut").options == {"samples": 1024, "interpolation": "linear"}
        assert get_method("pow2-schlick").options["max_squarings"] == 5
        assert get_method("pow2-schlick").options["target_error"] == pytest.approx(1 / 255)
        assert get_method("kuijk-blake").options == {"constants": "corrected"}


class TestExponent:
    @pytest.mark.parametrize("n", [0.0, 0.999, -4.0, 1024.5, 5000, np.nan, np.inf, -np.inf])
    def test_out_of_range_names_value_and_range(self, method, n):
        with pytest.raises(ValueError) as error:
            specular(0.5, n, method=method)
        message = str(error.value)
        assert repr(n) in message
        assert "[1, 1024]" in message

    @pytest.mark.parametrize("n", [256.5, 300, 1024])
    def test_lut_range_is_1_to_256(self, n):
        with pytest.raises(ValueError) as error:
            specular(0.5, n, method="lut")
        assert "[1, 256]" in str(error.value) and repr(n) in str(error.value)
        assert np.isfinite(specular(0.5, 256, method="lut"))

    @pytest.mark.parametrize("n", ["8", None, True, [8], np.array([8.0])])
    def test_non_real_exponent(self, n):
        with pytest.raises(ValueError):
            specular(0.5, n, method="schlick")

    @pytest.mark.parametrize("n", [8, 8.0, np.float32(8), np.int16(8), np.array(8.0)])
    def test_exponent_types(self, n):
        assert specular(0.5, n, method="exact") == 0.5**8

    def test_range_ends(self, method):
        high = get_method(method).n_range[1]
        for n in (1.0, high):
            y = specular(np.array([0.0, 0.5, 1.0]), n, method=method)
            assert np.all(np.isfinite(y))


class TestBackend:
    @pytest.mark.parametrize("backend", ["cuda", "NUMPY", "", None])
    def test_unknown_backend(self, backend):
        with pytest.raises(ValueError, match="valid backends are: auto, numpy, numba"):
            specular(0.5, 8, backend=backend)

    def test_auto_equals_numpy_on_small_arrays(self, method):
        t = np.linspace(0, 1, 257)
        n = exponents_for(method)[-1]
        np.testing.assert_array_equal(
            specular(t, n, method, backend="auto"), specular(t, n, method, backend="numpy")
        )


class TestDtype:
    @pytest.mark.parametrize("backend", BACKENDS)
    @pytest.mark.parametrize("dtype", [np.float32, np.float64])
    def test_floats_keep_their_dtype(self, method, backend, dtype):
        t = np.linspace(0, 1, 33, dtype=dtype)
        y = specular(t, 37.5, method, backend=backend)
        assert y.dtype == dtype and y.shape == t.shape

    @pytest.mark.parametrize("backend", BACKENDS)
    def test_float16_comes_back_as_float16(self, backend):
        t = np.linspace(0, 1, 33, dtype=np.float16)
        y = specular(t, 8, "pow2-schlick", backend=backend)
        assert y.dtype == np.float16
        expected = specular(t.astype(np.float32), 8, "pow2-schlick", backend=backend)
        np.testing.assert_array_equal(y, expected.astype(np.float16))

    def test_integers_booleans_and_lists_become_float64(self):
        for t in (np.array([0, 1]), np.array([False, True]), [0, 1], (0.0, 1.0)):
            y = specular(t, 8, "exact")
            assert y.dtype == np.float64
            np.testing.assert_array_equal(y, [0.0, 1.0])

    @pytest.mark.parametrize(
        "t, kind",
        [(0.5, np.float64), (np.float32(0.5), np.float32), (np.float64(0.5), np.float64)],
    )
    def test_scalars_come_back_as_numpy_scalars(self, t, kind):
        y = specular(t, 4, "exact")
        assert type(y) is kind and np.ndim(y) == 0

    def test_complex_is_refused(self):
        with pytest.raises(ValueError, match="complex"):
            specular(np.array([0.5 + 0.5j]), 8)

    def test_result_is_a_fresh_writeable_array(self, method):
        t = np.linspace(0, 1, 17)
        before = t.copy()
        y = specular(t, 8, method)
        assert y.flags.writeable and y.flags.owndata
        assert not np.shares_memory(y, t)
        np.testing.assert_array_equal(t, before)
        y[:] = -1.0  # writing into one result does not reach the next one
        assert np.all(specular(t, 8, method) >= 0)


class TestDomain:
    """t outside [0, 1] is clamped; NaN counts as t = 0; the output is always in [0, 1]."""

    @pytest.mark.parametrize("backend", BACKENDS)
    @pytest.mark.parametrize("dtype", [np.float32, np.float64])
    def test_special_value_combinations(self, method, backend, dtype):
        cases = special_value_arrays(3).astype(dtype)
        for n in exponents_for(method, (1.0, 7.0, 37.5, 256.0, 1024.0)):
            with np.errstate(all="raise"):
                y = specular(cases, n, method, backend=backend)
            assert y.dtype == dtype and y.shape == cases.shape
            assert not np.any(np.isnan(y)), (n, cases[np.isnan(y).any(axis=1)])
            assert np.all((y >= 0) & (y <= 1)), (n, y.min(), y.max())

    @pytest.mark.parametrize("backend", BACKENDS)
    def test_clamping(self, method, backend):
        for n in exponents_for(method, (1.0, 37.5, 256.0)):
            at_zero = specular(np.zeros(4), n, method, backend=backend)
            at_one = specular(np.ones(4), n, method, backend=backend)
            signed_zero = specular(np.full(4, -0.0), n, method, backend=backend)
            below = specular(np.array([-1e-300, -1e-7, -0.5, -np.inf]), n, method, backend=backend)
            above = specular(np.array([1 + 1e-15, 1.5, 1e300, np.inf]), n, method, backend=backend)
            nan = specular(np.full(4, np.nan), n, method, backend=backend)
            # -0.0 is zero, not negative; a negative N.H and NaN give no light at all.
            np.testing.assert_array_equal(signed_zero, at_zero)
            np.testing.assert_array_equal(below, np.zeros(4))
            np.testing.assert_array_equal(nan, np.zeros(4))
            np.testing.assert_array_equal(above, at_one)

    @pytest.mark.parametrize("t", SPECIAL_VALUES)
    def test_scalar_special_values(self, method, t):
        for n in exponents_for(method, (1.0, 256.0)):
            y = specular(t, n, method)
            assert 0.0 <= y <= 1.0

    def test_nan_and_negative_cosines_give_no_light(self):
        for method in ALL_METHODS:
            for n in (1.0, 64.0):
                assert specular(np.nan, n, method) == 0.0
                assert specular(-0.5, n, method) == 0.0
        # t = 0 itself is the method's own value: the truncated series has risen again to its
        # clamp by then (the paper's Fig. 1), Lyon's lobe for n = 1 has not ended.
        assert specular(0.0, 64, "taylor") == 1.0
        assert specular(0.0, 1, "lyon") == pytest.approx((1 - 1 / 4) ** 4)


def _reference_shapes(t: np.ndarray):
    """The same 24 cosines as a 1-D, 2-D, 3-D, Fortran-ordered and strided array."""
    padded = np.zeros(48)
    padded[::2] = t
    return {
        "1-D": t,
        "2-D": t.reshape(4, 6),
        "3-D": t.reshape(2, 3, 4),
        "Fortran": np.asfortranarray(t.reshape(4, 6)),
        "strided": padded[::2],
        "transposed": t.reshape(6, 4).T,
    }


class TestShapes:
    @pytest.mark.parametrize("backend", BACKENDS)
    def test_same_result_for_any_shape(self, method, backend):
        t = np.concatenate([np.linspace(0.0, 1.0, 20), [0.999, -0.5, 1.5, np.nan]])
        for n in exponents_for(method, SHAPE_EXPONENTS):
            flat = specular(t, n, method, backend=backend)
            scalars = np.array([specular(float(x), n, method, backend=backend) for x in t])
            np.testing.assert_array_equal(flat, scalars)
            for name, shaped in _reference_shapes(t).items():
                y = specular(shaped, n, method, backend=backend)
                assert y.shape == shaped.shape, name
                np.testing.assert_array_equal(
                    y,
                    specular(np.ascontiguousarray(shaped), n, method, backend=backend),
                    err_msg=name,
                )
                np.testing.assert_array_equal(np.sort(y, axis=None), np.sort(flat), err_msg=name)

    @pytest.mark.parametrize("backend", BACKENDS)
    @pytest.mark.parametrize("shape", [(0,), (0, 3), (2, 0, 4)])
    def test_empty_arrays(self, method, backend, shape):
        y = specular(np.empty(shape), 8, method, backend=backend)
        assert y.shape == shape and y.dtype == np.float64

    def test_zero_dimensional_array(self, method):
        y = specular(np.array(0.9), 8, method)
        assert np.ndim(y) == 0
        assert y == specular(np.array([0.9]), 8, method)[0]

    def test_lists_and_nested_lists(self):
        nested = [[0.0, 0.5], [0.9, 1.0]]
        np.testing.assert_array_equal(
            specular(nested, 8, "schlick"), specular(np.array(nested), 8, "schlick")
        )


class TestPrepare:
    def test_prepared_is_cached(self):
        assert prepare("pow2-schlick", 64) is prepare("Pow2_Schlick", 64.0)

    def test_params_are_public(self):
        assert set(prepare("pow2-schlick", 64).params) == {"k", "squarings", "power"}
        params = prepare("pow2-schlick", 64, squarings=4).params
        assert params["power"] == 16 and params["squarings"] == 4
        assert prepare("lut", 8).params["memory_bytes"] == 256 * 1024 * 4
        assert prepare("scaled-schlick", 64, a=70.0).params == {"a": 70.0}

    def test_top_level_api(self):
        for name in specshade.__all__:
            assert hasattr(specshade, name)


def test_a_fresh_lut_exponent_under_strict_numpy_errors():
    # Building a table row underflows by design; a caller's np.errstate(all="raise") must not
    # turn that into an error (n = 177.25 is used nowhere else, so its row is built here).
    with np.errstate(all="raise"):
        y = specular(np.array([0.0, 0.5, 1.0]), 177.25, "lut")
    np.testing.assert_allclose(y, [0.0, 0.0, 1.0], atol=1e-30)


def _peak_traced_bytes(function) -> int:
    """The most memory numpy allocated (tracemalloc counts array data) while ``function`` ran."""
    import tracemalloc

    tracemalloc.start()
    try:
        function()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


class TestNoCopyAndOut:
    """The public call returns the kernel's own array, and writes into ``out`` where given."""

    SIZE = 1 << 20

    @pytest.mark.parametrize("method", ["schlick", "pow2-schlick", "exact", "taylor"])
    @pytest.mark.parametrize("shape", [(1 << 20,), (1024, 1024)])
    def test_the_compiled_path_allocates_its_result_once(self, method, shape):
        t = np.random.default_rng(1).random(shape, dtype=np.float32)
        specular(t, 64, method, backend="numba")  # compile and fit outside the measurement
        peak = _peak_traced_bytes(lambda: specular(t, 64, method, backend="numba"))
        # One result array and a few small objects; a copy of it would double this.
        assert peak < 1.1 * t.nbytes, peak / t.nbytes
        y = specular(t, 64, method, backend="numba")
        assert y.flags.owndata and y.flags.c_contiguous and y.flags.writeable
        assert y.shape == shape and y.dtype == np.float32

    @pytest.mark.parametrize("method", ["schlick", "pow2-schlick", "exact"])
    def test_out_allocates_nothing_on_the_compiled_path(self, method):
        t = np.random.default_rng(2).random(self.SIZE, dtype=np.float32)
        out = np.empty_like(t)
        specular(t, 64, method, backend="numba", out=out)
        peak = _peak_traced_bytes(lambda: specular(t, 64, method, backend="numba", out=out))
        assert peak < 0.01 * t.nbytes, peak / t.nbytes

    # One path, whatever the method: every dtype, shape and backend with one method, and
    # every method with one shape.
    @pytest.mark.parametrize("backend", ["numpy", "numba", "auto"])
    @pytest.mark.parametrize("dtype", [np.float32, np.float64, np.float16])
    @pytest.mark.parametrize("shape", [(7,), (3, 5), (), (0,), (40000,)])
    def test_out_is_filled_and_returned(self, backend, dtype, shape):
        self._check_out("pow2-schlick", backend, dtype, shape)

    @pytest.mark.parametrize("backend", ["numpy", "numba"])
    def test_out_is_filled_and_returned_by_every_method(self, method, backend):
        self._check_out(method, backend, np.float32, (3, 5))

    @staticmethod
    def _check_out(method, backend, dtype, shape):
        t = np.random.default_rng(3).random(shape).astype(dtype)
        if shape:
            t.reshape(-1)[:4] = np.array([-1.0, np.nan, 2.0, 0.0])[: t.size]
        expected = specular(t, 8, method, backend=backend)
        out = np.full(shape, 7.0, dtype=dtype)
        result = specular(t, 8, method, backend=backend, out=out)
        assert result is out
        np.testing.assert_array_equal(out, expected)

    @pytest.mark.parametrize("backend", ["numpy", "numba"])
    @pytest.mark.parametrize("dtype", [np.float32, np.float64])
    def test_out_may_be_t_itself(self, method, backend, dtype):
        # Negative and NaN cosines must still give 0 where t itself is overwritten (lyon,
        # taylor and others are not 0 at t = 0).
        t = np.concatenate([np.linspace(-0.5, 1.5, 101), [np.nan, -np.inf, np.inf, -0.0]])
        t = t.astype(dtype)
        expected = specular(t, 1, method, backend=backend)
        assert specular(t, 1, method, backend=backend, out=t) is t
        np.testing.assert_array_equal(t, expected)

    @pytest.mark.parametrize("backend", ["numpy", "numba"])
    def test_integer_cosines_write_a_float64_out(self, backend):
        out = np.empty(3)
        specular(np.array([0, 1, 2]), 8, "exact", backend=backend, out=out)
        np.testing.assert_array_equal(out, [0.0, 1.0, 1.0])

    @pytest.mark.parametrize(
        "out, match",
        [
            (np.empty(6, dtype=np.float32), r"out has shape \(6,\); t has shape \(5,\)"),
            (np.empty((5, 1), dtype=np.float32), r"out has shape"),
            (
                np.empty(5, dtype=np.float64),
                r"out has dtype float64; the lobe of this t is float32",
            ),
            (np.empty(5, dtype=">f4"), r"out has dtype >f4"),
            (np.empty(10, dtype=np.float32)[::2], r"C-contiguous"),
            ([0.0] * 5, r"out must be a numpy array, not list"),
            (np.ma.masked_array(np.empty(5, dtype=np.float32)), r"not MaskedArray"),
        ],
    )
    @pytest.mark.parametrize("backend", ["numpy", "numba"])
    def test_unsuitable_out_is_refused(self, out, match, backend):
        t = np.linspace(0, 1, 5, dtype=np.float32)
        with pytest.raises(ValueError, match=match):
            specular(t, 8, "schlick", backend=backend, out=out)

    @pytest.mark.parametrize("backend", ["numpy", "numba"])
    def test_read_only_and_overlapping_out_are_refused(self, backend):
        t = np.linspace(0, 1, 6, dtype=np.float32)
        read_only = np.empty(5, dtype=np.float32)
        read_only.setflags(write=False)
        with pytest.raises(ValueError, match=r"read-only"):
            specular(t[:5], 8, "schlick", backend=backend, out=read_only)
        buffer = np.linspace(0, 1, 6, dtype=np.float32)
        with pytest.raises(ValueError, match=r"overlaps t"):
            specular(buffer[:5], 8, "schlick", backend=backend, out=buffer[1:])
        np.testing.assert_array_equal(buffer, t)  # nothing was written

    def test_a_scalar_t_fills_a_zero_dimensional_out(self):
        out = np.empty((), dtype=np.float64)
        assert specular(0.5, 2, "exact", out=out) is out and out == 0.25
