"""specshade.codegen: traced formulas and the code printed from them, proven by real compilers.

What each check holds the emitted code to:

* the graph itself, replayed in numpy, gives ``specular(t, n, method, backend="numpy")`` bit
  for bit, for every registered method (no compiler involved);
* C (cc as C99, g++ as C++): compiled with ``-O2 -ffp-contract=off -fno-fast-math`` and run
  on 2**17 float32 cosines (0, -0.0, subnormals, values just below 1, 1, NaN, +-inf,
  negatives, random magnitudes); bit for bit numpy's result wherever the formula has no
  transcendental function; where it has one (``acosf``, ``cosf``, ``powf`` of glibc beside
  numpy's own SIMD versions), inside the envelope derived from both libraries' documented
  accuracy (:data:`C_LIBRARY_ULPS`). ``fma=True`` is held bit for bit to the fused graph
  evaluated with a correctly rounded fma;
* GLSL 100, 300 es, 330, 450: compiled by glslangValidator (the reference front end); 330
  and 450 also to SPIR-V, for OpenGL and Vulkan, checked by spirv-val; ES 3.00 cannot be
  turned into SPIR-V (glslang needs ES 3.10), ES 1.00 neither;
* HLSL 5_0, 6_0: glslangValidator's HLSL front end to SPIR-V, spirv-val;
* WGSL: a real compute pass through wgpu on Mesa's lavapipe (Vulkan on the CPU), 2**20
  cosines per method, held to numpy within the envelope of the WGSL specification's
  accuracy for division and each transcendental (:func:`wgsl_error`), plus a few ulps for
  the simplifications WGSL lets a compiler make (it has no ``precise``);
* Metal: no Metal compiler runs on Linux. The MSL is compiled as C++14 by g++ against
  stand-ins for the ``metal::`` functions and the ``constant`` address space written below,
  and run: that checks the syntax that MSL shares with C++, the names and arity of the
  functions, and the order of operations, but not MSL's own rules (address spaces, its
  standard library's exact declarations) nor Apple's compiler or GPUs.
"""

from __future__ import annotations

import ctypes
import math
import re
import shutil
import subprocess
import textwrap
import time

import numpy as np
import pytest

import specshade
from specshade import lobes
from specshade._ops import gather, where_less
from specshade.codegen import (
    DEFAULT_VERSIONS,
    LANGUAGES,
    VERSIONS,
    TraceError,
    shader_source,
    trace,
    trace_method,
)
from specshade.codegen.emit import emit, language_for
from specshade.codegen.evaluate import (
    envelope,
    evaluate,
    fma_float32,
    ulp_distance,
    ulp_envelope,
)
from specshade.codegen.rewrite import fuse_multiply_add
from specshade.codegen.trace import TRANSCENDENTAL
from specshade.lobes import LobeMethod, Prepared

EXPONENTS = (1, 2, 7.5, 64, 256, 1000)
CASES = [
    (method, n)
    for method in specshade.method_names()
    for n in EXPONENTS
    if specshade.get_method(method).n_range[0] <= n <= specshade.get_method(method).n_range[1]
]
C_FLAGS = ["-O2", "-ffp-contract=off", "-fno-fast-math", "-Wall", "-Wextra", "-Werror"]

# Largest error, in ulps of the result, of a float32 transcendental function in numpy plus
# that of the same function in glibc: numpy's SIMD float32 functions (its own sin/cos, and
# SVML's acos and pow on AVX-512) are documented within 4 ulps (numpy 1.22 release notes,
# "Vectorize umath module using AVX-512"; numpy.cos: 1.49), glibc's acosf, cosf and powf
# within 1 ulp ("Known Maximum Errors in Math Functions", x86_64, glibc manual).
C_LIBRARY_ULPS = 4 + 1


def _has(program: str) -> bool:
    return shutil.which(program) is not None


def cosines(count: int, seed: int = 2024) -> np.ndarray:
    """``count`` float32 cosines: the special values first, then dense and random ones."""
    one = np.float32(1.0)
    below_one = one - np.arange(1, 4097, dtype=np.float32) * np.float32(2.0**-24)
    special = np.array(
        [
            0.0,
            -0.0,
            1.0,
            np.nan,
            -np.nan,
            np.inf,
            -np.inf,
            -1.0,
            -1e-30,
            -1e-45,
            1e-45,
            1e-40,
            2.0**-126,
            np.nextafter(np.float32(2.0**-126), np.float32(0)),
            1e-38,
            np.nextafter(one, np.float32(2)),
            2.0,
            1e30,
            np.finfo(np.float32).max,
            0.5,
            np.float32(0.5) - np.float32(2.0**-25),
            1e-7,
            1e-20,
        ],
        dtype=np.float32,
    )
    rng = np.random.default_rng(seed)
    rest = count - special.size - below_one.size
    uniform = rng.random(rest // 2, dtype=np.float32)
    # Every binade of [0, 1] equally: random bit patterns up to that of 1.0.
    bits = rng.integers(0, 0x3F800001, size=rest - rest // 2, dtype=np.uint32).view(np.float32)
    return np.concatenate([special, below_one, uniform, bits]).astype(np.float32)


COSINES = cosines(1 << 17)


def _renamed(source: str, number: int) -> str:
    """``source`` with ``spec_lobe`` (and its table) renamed, so that many fit in one file."""
    return re.sub(r"\bspec_lobe", f"lobe_{number}", source)


def _reference(method, n, t=COSINES):
    return specshade.specular(t, n, method=method, backend="numpy")


def _has_transcendental(graph) -> bool:
    return any(node.op in TRANSCENDENTAL for node in graph.nodes)


def _ulps_of(values: np.ndarray) -> np.ndarray:
    return np.spacing(np.abs(values.astype(np.float32))).astype(np.float64)


# ---------------------------------------------------------------------------------------------
# The graph, without compilers.


@pytest.mark.parametrize(("method", "n"), CASES)
def test_graph_replays_numpy_bit_for_bit(method, n):
    graph = trace_method(method, n)
    replayed = evaluate(graph, COSINES)
    expected = _reference(method, n)
    assert replayed.dtype == np.float32
    np.testing.assert_array_equal(replayed.view(np.uint32), expected.view(np.uint32))


def test_graph_keeps_order_association_and_constants():
    # schlick: t / (1 + c (1 - t)), c = n - 1 computed in float64 then rounded once.
    graph = trace_method("schlick", 7.5)
    ops = [node.op for node in graph.formula_nodes()]
    assert ops == ["subtract", "multiply", "add", "divide"]
    multiply = graph.formula_nodes()[1]
    assert multiply.inputs[0].value == np.float32(6.5)
    # lut: last - 1.0 is Python arithmetic, the table a float32 constant array.
    graph = trace_method("lut", 64)
    (table,) = graph.tables()
    prepared = lobes.prepare("lut", 64)
    np.testing.assert_array_equal(table.value, prepared.args[0])
    constants = {float(node.value) for node in graph.nodes if node.op == "constant"}
    assert 1022.0 in constants  # (samples - 1) - 1, folded by Python as numpy sees it


def test_shared_subexpressions_are_one_node():
    graph = trace_method("kuijk-blake", 64)
    (angle,) = [node for node in graph.nodes if node.op == "arccos"]
    assert graph.uses()[angle] == 4  # alpha * alpha (twice), min(alpha, b), alpha < a


def test_fused_graph_is_rounded_once():
    graph = fuse_multiply_add(trace_method("chebyshev", 64))
    assert graph.count("fma") == 7 and graph.count("multiply") == 0
    a = np.float32(1.0) + np.float32(2.0**-23)
    exact = fma_float32(a, a, -(a * a))  # the rounding error of a * a, exactly
    assert float(exact) == 2.0**-46


def test_fma_float32_matches_exact_rationals():
    from fractions import Fraction

    rng = np.random.default_rng(7)
    a, b, c = (rng.standard_normal(2000).astype(np.float32) for _ in range(3))
    got = fma_float32(a, b, c)
    for x, y, z, r in zip(a, b, c, got):
        exact = Fraction(float(x)) * Fraction(float(y)) + Fraction(float(z))
        # The float32 nearest to the exact value (ties to even): compare with neighbours.
        candidates = [np.nextafter(r, np.float32(-np.inf)), r, np.nextafter(r, np.float32(np.inf))]
        distances = [abs(Fraction(float(v)) - exact) for v in candidates]
        assert distances[1] <= min(distances)


def test_trace_refuses_what_a_graph_cannot_hold():
    def python_if(x):
        return x if x < 0.5 else 1.0 - x

    def numpy_function(x):
        return np.clip(x, 0.0, 1.0)

    def float64_scalar(x):
        return x * np.float64(2.0)

    def math_function(x):
        return math.cos(x)

    def power_operator(x):
        return x**2

    def constant_select(x):
        return where_less(x, 0.5, 0.0, 1.0)

    for formula, words in [
        (python_if, "where_less"),
        (numpy_function, "numpy.clip"),
        (float64_scalar, "float64"),
        (math_function, "Python number"),
        (power_operator, "numpy.power"),
        (constant_select, "two Python constants"),
    ]:
        with pytest.raises(TraceError, match=words):
            trace(Prepared(formula, (), {}))
    # numpy float32 constants are float32 already: accepted.
    trace(Prepared(lambda x: x * np.float32(0.5), (), {}))


def test_guards_are_proven_before_printing():
    negative_base = Prepared(lambda x: np.power(x - 0.5, 2.5), (), {})
    with pytest.raises(ValueError, match="base may be negative"):
        emit(trace(negative_base), language_for("c"))
    zero_exponent = Prepared(lambda x: np.power(x, 0.0), (), {})
    with pytest.raises(ValueError, match="exponent may be 0"):
        emit(trace(zero_exponent), language_for("glsl"))
    table = np.linspace(0, 1, 4, dtype=np.float32)
    outside = Prepared(lambda x, row: gather(row, np.floor(x * 4.0)), (table,), {})
    with pytest.raises(ValueError, match="outside the 4 entries"):
        emit(trace(outside), language_for("wgsl"))


def test_bad_arguments_list_the_valid_ones():
    with pytest.raises(ValueError, match="valid languages are: c, glsl, hlsl, metal, wgsl"):
        shader_source("schlick", 8, language="cuda")
    with pytest.raises(ValueError, match="'100', '300 es', '330', '450'"):
        shader_source("schlick", 8, language="glsl", version="410")
    with pytest.raises(ValueError, match="'5_0', '6_0'"):
        shader_source("schlick", 8, language="hlsl", version="4_0")
    with pytest.raises(ValueError, match="has no versions"):
        shader_source("schlick", 8, language="wgsl", version="1.0")
    with pytest.raises(ValueError, match="accepted options: squarings"):
        shader_source("lyon", 8, language="c", slope=3)
    with pytest.raises(ValueError, match="True or False"):
        shader_source("schlick", 8, language="c", fma=1)
    with pytest.raises(ValueError, match="uniform"):
        shader_source("schlick", 8, language="glsl", uniform=True)
    with pytest.raises(ValueError, match="outside the range"):
        shader_source("lut", 300, language="c")
    with pytest.raises(ValueError, match="version '300 es'"):
        shader_source("lut", 64, language="glsl", version="100")
    with pytest.raises(ValueError, match="use version '450'"):
        shader_source("chebyshev", 64, language="glsl", version="330", fma=True)
    assert set(LANGUAGES) == set(VERSIONS) == set(DEFAULT_VERSIONS)


def test_constants_read_back_as_the_same_float32():
    source = shader_source("scaled-schlick", 100, language="c")
    prepared = lobes.prepare("scaled-schlick", 100)
    printed = [float(text) for text in re.findall(r"(-?[0-9.]+(?:e[-+]?[0-9]+)?)f\b", source)]
    assert np.float32(prepared.args[0]) in [np.float32(v) for v in printed]
    assert all(np.float32(v) == v for v in printed)  # nine digits read back exactly


# ---------------------------------------------------------------------------------------------
# C and C++.


_INPUTS = ("t", "n")


def _c_dispatcher(count: int, arity: int = 1) -> str:
    """``evaluate_lobe(which, t[, n], out, count)``: lobe ``which`` of ``lobe_0``... on each
    value (``arity`` 2: a run-time exponent per value too)."""
    entries = ", ".join(f"lobe_{k}" for k in range(count))
    names = _INPUTS[:arity]
    types = ", ".join(["float"] * arity)
    arrays = "".join(f"const float *{name}, " for name in names)
    values = ", ".join(f"{name}[i]" for name in names)
    return textwrap.dedent(f"""
        typedef float (*specshade_lobe)({types});
        static const specshade_lobe lobes[] = {{{entries}}};
        #ifdef __cplusplus
        extern "C"
        #endif
        void evaluate_lobe(int which, {arrays}float *out, long count)
        {{
            for (long i = 0; i < count; ++i)
                out[i] = lobes[which]({values});
        }}
        """)


def _build(sources: list[str], compiler: list[str], suffix: str, directory, prelude="",
           arity: int = 1):  # fmt: skip
    """Compile ``sources`` (each a ``spec_lobe``) into one library; returns ``call(which,
    t[, n])``, the float32 values of lobe ``which``."""
    text = prelude + "\n".join(_renamed(s, k) for k, s in enumerate(sources))
    text += _c_dispatcher(len(sources), arity)
    path = directory / f"lobes{suffix}"
    path.write_text(text)
    library = directory / f"lobes{suffix}.so"
    run = subprocess.run(
        [*compiler, *C_FLAGS, "-shared", "-fPIC", "-o", str(library), str(path), "-lm"],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr[-4000:]
    loaded = ctypes.CDLL(str(library))
    loaded.evaluate_lobe.argtypes = (
        [ctypes.c_int] + [ctypes.c_void_p] * (arity + 1) + [ctypes.c_long]
    )

    def call(which: int, *inputs) -> np.ndarray:
        arrays = [np.ascontiguousarray(a, dtype=np.float32) for a in inputs]
        out = np.empty_like(arrays[0])
        loaded.evaluate_lobe(which, *(a.ctypes.data for a in arrays), out.ctypes.data, out.size)
        return out

    return call


def _c_envelope(graph, t):
    """Every value the lobe can take when each transcendental function returns any float32
    within :data:`C_LIBRARY_ULPS` of numpy's: C's result is one of them."""
    uncertain = {node: C_LIBRARY_ULPS for node in graph.nodes if node.op in TRANSCENDENTAL}
    return ulp_envelope(graph, t, uncertain)


def _assert_inside(graph, got, expected, t, low, high, slack=0.0):
    outside = np.flatnonzero((got < low - slack) | (got > high + slack) | np.isnan(got))
    assert outside.size == 0, (
        f"{graph.method} n={graph.n:g}: {outside.size} values outside the envelope, first at "
        f"t={t[outside[0]]!r}: {got[outside[0]]!r} not in [{low[outside[0]]!r}, "
        f"{high[outside[0]]!r}] (numpy {expected[outside[0]]!r})"
    )


def _check_against(graph, got, expected, t) -> str:
    """Bit for bit without transcendentals; else inside :func:`_c_envelope`. Returns how far
    ``got`` is from ``expected``."""
    differ = got.view(np.uint32) != expected.view(np.uint32)
    if not differ.any():
        return "bit-identical"
    mismatch = np.flatnonzero(differ)
    assert _has_transcendental(graph), (
        f"{graph.method} n={graph.n:g}: {mismatch.size} values differ, first at "
        f"t={t[mismatch[0]]!r}: {got[mismatch[0]]!r} vs {expected[mismatch[0]]!r}"
    )
    # Elsewhere got is expected, which lies inside; the envelope is needed only here.
    t, got, expected = t[differ], got[differ], expected[differ]
    _assert_inside(graph, got, expected, t, *_c_envelope(graph, t))
    return _agreement(differ.mean(), got, expected)


def _agreement(share: float, got, expected) -> str:
    """How far ``got`` is from ``expected``: the share of values that differ, the largest
    absolute difference, and the largest in ulps where the lobe is at least 1/1024 (below,
    the ulp is so small that ulps say nothing about what a display shows)."""
    absolute = np.abs(got.astype(np.float64) - expected)
    visible = np.abs(expected) >= 2.0**-10
    ulps = int(ulp_distance(got[visible], expected[visible]).max()) if visible.any() else 0
    return f"{100 * share:.2f} % differ, max {absolute.max():.1e} ({ulps} ulps above 1/1024)"


@pytest.fixture(scope="module")
def c_sources():
    return [shader_source(method, n, language="c") for method, n in CASES]


@pytest.fixture(scope="module")
def c_library(c_sources, tmp_path_factory):
    if not _has("cc"):
        pytest.skip("needs a C compiler (cc)")
    return _build(
        c_sources, ["cc", "-std=c99", "-pedantic", "-x", "c"], ".c", tmp_path_factory.mktemp("c")
    )


@pytest.mark.slow
def test_c_matches_numpy(c_library):
    agreement = {}
    for k, (method, n) in enumerate(CASES):
        graph = trace_method(method, n)
        got = c_library(k, COSINES)
        agreement[(method, n)] = _check_against(graph, got, _reference(method, n), COSINES)
    print("\nC: " + "; ".join(f"{m} {n:g}: {a}" for (m, n), a in agreement.items()))
    exact_methods = {m for (m, n), a in agreement.items() if a == "bit-identical"}
    assert {
        "schlick",
        "scaled-schlick",
        "pow2-schlick",
        "pow2-linear",
        "lyon",
        "chebyshev",
        "lut",
    } <= exact_methods


@pytest.mark.slow
@pytest.mark.skipif(not _has("g++"), reason="needs g++")
def test_cpp_compiles_the_c_and_agrees_bit_for_bit(c_sources, c_library, tmp_path):
    cpp = _build(c_sources, ["g++", "-std=c++11", "-pedantic", "-x", "c++"], ".cpp", tmp_path)
    for k, case in enumerate(CASES):
        np.testing.assert_array_equal(
            cpp(k, COSINES).view(np.uint32),
            c_library(k, COSINES).view(np.uint32),
            err_msg=str(case),
        )


@pytest.mark.slow
@pytest.mark.skipif(not _has("cc"), reason="needs cc")
def test_c_with_fma_matches_the_fused_graph(tmp_path):
    cases = [case for case in CASES if case[1] in (2, 64, 1000)]
    sources = [shader_source(method, n, language="c", fma=True) for method, n in cases]
    assert sum("fmaf(" in s for s in sources) > len(cases) // 2
    run = _build(sources, ["cc", "-std=c99", "-x", "c"], ".c", tmp_path)
    for k, (method, n) in enumerate(cases):
        graph = fuse_multiply_add(trace_method(method, n))
        _check_against(graph, run(k, COSINES), evaluate(graph, COSINES), COSINES)


# ---------------------------------------------------------------------------------------------
# GLSL and HLSL through glslang, SPIR-V through spirv-val.

_GLSL_SHADER = {
    "100": (
        "#version 100\nprecision highp float;\nvarying float v_t;\n",
        "void main()\n{{\n    gl_FragColor = vec4({total});\n}}\n",
    ),
    "300 es": (
        "#version 300 es\nprecision highp float;\nin float v_t;\nout vec4 color;\n",
        "void main()\n{{\n    color = vec4({total});\n}}\n",
    ),
    "330": (
        "#version 330 core\n#extension GL_ARB_separate_shader_objects : enable\n"
        "layout(location = 0) in float v_t;\nlayout(location = 0) out vec4 color;\n",
        "void main()\n{{\n    color = vec4({total});\n}}\n",
    ),
    "450": (
        "#version 450\nlayout(location = 0) in float v_t;\nlayout(location = 0) out vec4 color;\n",
        "void main()\n{{\n    color = vec4({total});\n}}\n",
    ),
}
# How each version is turned into SPIR-V (ES 1.00 and 3.00 cannot be).
_SPIRV_TARGETS = {"330": [("-G", "opengl4.5")], "450": [("-V", "vulkan1.0"), ("-G", "opengl4.5")]}


def _hlsl_to_spirv(name: str, directory) -> None:
    """Compile the HLSL file ``name`` (entry point ``main``, fragment stage) to SPIR-V with
    glslang's HLSL front end, and validate it with spirv-val."""
    spirv = name.rsplit(".", 1)[0] + ".spv"
    _run(["glslangValidator", "-D", "-V", "-e", "main", "-S", "frag", "-o", spirv, name],
         directory)  # fmt: skip
    _run(["spirv-val", spirv], directory)


def _run(command, cwd):
    run = subprocess.run(command, cwd=cwd, capture_output=True, text=True)
    assert run.returncode == 0, f"{' '.join(command)}\n{run.stdout[-4000:]}{run.stderr[-2000:]}"
    return run


def _glsl_shader(version: str, cases, fma=False, input_name="v_t") -> tuple[str, int]:
    head, main = _GLSL_SHADER[version]
    functions, calls = [], []
    for k, (method, n) in enumerate(cases):
        try:
            source = shader_source(method, n, language="glsl", version=version, fma=fma)
        except ValueError as error:
            assert version == "100" and method == "lut", error
            continue
        functions.append(_renamed(source, k))
        calls.append(f"lobe_{k}({input_name})")
    return head + "\n".join(functions) + main.format(total=" + ".join(calls)), len(calls)


@pytest.mark.slow
@pytest.mark.skipif(
    not _has("glslangValidator") or not _has("spirv-val"),
    reason="needs glslang-tools and spirv-tools (apt-get install glslang-tools spirv-tools)",
)
@pytest.mark.parametrize("version", VERSIONS["glsl"])
def test_glsl_compiles(version, tmp_path):
    shader, count = _glsl_shader(version, CASES)
    expected = len(CASES) - (sum(m == "lut" for m, _ in CASES) if version == "100" else 0)
    assert count == expected
    (tmp_path / "lobes.frag").write_text(shader)
    _run(["glslangValidator", "lobes.frag"], tmp_path)
    for flag, environment in _SPIRV_TARGETS.get(version, []):
        _run(["glslangValidator", flag, "-o", "lobes.spv", "lobes.frag"], tmp_path)
        _run(["spirv-val", "--target-env", environment, "lobes.spv"], tmp_path)
        disassembly = (
            _run(["spirv-dis", "lobes.spv"], tmp_path).stdout if _has("spirv-dis") else ""
        )
        if version == "450" and disassembly:
            assert "NoContraction" in disassembly  # 'precise': no fusing behind our back
    if version == "450":
        shader, _ = _glsl_shader("450", CASES[:12], fma=True)
        (tmp_path / "fused.frag").write_text(shader)
        _run(["glslangValidator", "-V", "-o", "fused.spv", "fused.frag"], tmp_path)
        _run(["spirv-val", "fused.spv"], tmp_path)


@pytest.mark.slow
@pytest.mark.skipif(
    not _has("glslangValidator") or not _has("spirv-val"),
    reason="needs glslang-tools and spirv-tools",
)
@pytest.mark.parametrize("version", VERSIONS["hlsl"])
@pytest.mark.parametrize("fma", [False, True])
def test_hlsl_compiles_to_valid_spirv(version, fma, tmp_path):
    functions = [
        _renamed(shader_source(method, n, language="hlsl", version=version, fma=fma), k)
        for k, (method, n) in enumerate(CASES)
    ]
    total = " + ".join(f"lobe_{k}(t)" for k in range(len(CASES)))
    main = (
        f"\nfloat4 main(float t : TEXCOORD0) : SV_Target\n{{\n    return float4({total}, "
        f"0.0f, 0.0f, 1.0f);\n}}\n"
    )
    (tmp_path / "lobes.hlsl").write_text("\n".join(functions) + main)
    _hlsl_to_spirv("lobes.hlsl", tmp_path)


# ---------------------------------------------------------------------------------------------
# Metal, as C++ against stand-ins.

METAL_STAND_INS = r"""
// Stand-ins for what the emitted MSL takes from <metal_stdlib>, so that g++ can compile it.
#include <math.h>
#define constant const
namespace metal {
inline float acos(float x) { return ::acosf(x); }
inline float cos(float x) { return ::cosf(x); }
inline float sin(float x) { return ::sinf(x); }
inline float atan(float x) { return ::atanf(x); }
inline float sqrt(float x) { return ::sqrtf(x); }
inline float exp(float x) { return ::expf(x); }
inline float exp2(float x) { return ::exp2f(x); }
inline float log(float x) { return ::logf(x); }
inline float log2(float x) { return ::log2f(x); }
inline float pow(float x, float y) { return ::powf(x, y); }
inline float floor(float x) { return ::floorf(x); }
inline float rint(float x) { return ::rintf(x); }
inline float fma(float a, float b, float c) { return ::fmaf(a, b, c); }
inline float max(float x, float y) { return x < y ? y : x; }
inline float min(float x, float y) { return y < x ? y : x; }
inline float clamp(float x, float low, float high) { return min(max(x, low), high); }
}
"""


@pytest.mark.slow
@pytest.mark.skipif(not _has("g++"), reason="needs g++")
def test_metal_parses_as_cpp_and_runs_as_c(c_library, tmp_path):
    sources = [shader_source(method, n, language="metal") for method, n in CASES]
    metal = _build(
        sources,
        ["g++", "-std=c++14", "-x", "c++"],
        ".metal.cpp",
        tmp_path,
        prelude=METAL_STAND_INS,
    )
    c = c_library
    for k, case in enumerate(CASES):
        # The same values as C's (max, min and clamp may differ only in the sign of 0).
        np.testing.assert_array_equal(metal(k, COSINES), c(k, COSINES), err_msg=str(case))


# ---------------------------------------------------------------------------------------------
# WGSL, on a real Vulkan driver.

_WGSL_MAIN = """
@group(0) @binding(0) var<storage, read> cosines: array<f32>;
@group(0) @binding(1) var<storage, read_write> lobes: array<f32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x < arrayLength(&cosines)) {
        lobes[id.x] = spec_lobe(cosines[id.x]);
    }
}
"""
LAVAPIPE_ICD = "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json"
# What the corners of the envelope leave out: float32 rounding downstream of the moved
# values, and the simplifications a WGSL compiler may make since WGSL has no 'precise'
# (lavapipe turns 1 - (1 - x) into x, pow2-linear at n = 1): a few ulps of 1, times 2**j
# where j squarings follow (j <= 5 in these cases).
WGSL_ROUNDING_SLACK = 2.0**-23 * 4 * 2**5


def wgsl_error(node, value, operands):
    """The largest error the WGSL specification allows each operation ("Floating Point
    Accuracy"): ``x / y`` 2.5 ulps; ``exp2(x)`` $3 + 2|x|$ ulps; ``log2`` absolute
    $2^{-21}$ on [0.5, 2], else 3 ulps; ``acos`` inherited from ``atan2`` (4096 ulps); ``cos``
    absolute $2^{-11}$ on $[-\\pi, \\pi]$; ``pow(x, y)`` inherited from
    ``exp2(y * log2(x))``, with ``log2`` absolute $2^{-21}$ on [0.5, 2] (else 3 ulps) and
    ``exp2`` $3 + 2|z|$ ulps of its argument $z$."""
    ulp = _ulps_of(value)
    if node.op == "divide":
        return 2.5 * ulp
    if node.op == "sqrt":  # inherited from 1.0 / inverseSqrt(x): 2 ulps, then 2.5
        return 5.0 * ulp
    if node.op == "arccos":
        return 4096.0 * ulp
    if node.op == "cos":
        return np.full(value.shape, 2.0**-11)
    if node.op == "exp2":
        (x,) = (np.asarray(v, dtype=np.float64) for v in operands)
        return (3.0 + 2.0 * np.abs(x)) * ulp
    if node.op == "log2":
        (x,) = (np.asarray(v, dtype=np.float64) for v in operands)
        return np.where((x >= 0.5) & (x <= 2.0), 2.0**-21, 3.0 * ulp)
    if node.op == "power":
        x, y = (np.asarray(v, dtype=np.float64) for v in operands)
        with np.errstate(all="ignore"):
            log2 = np.log2(x)
            log_error = np.where(
                (x >= 0.5) & (x <= 2.0),
                2.0**-21,
                3.0 * np.spacing(np.abs(log2).astype(np.float32)).astype(np.float64),
            )
            z = y * log2
            z_error = np.abs(y) * log_error + np.spacing(np.abs(z).astype(np.float32))
            relative = np.log(2.0) * z_error + (3.0 + 2.0 * np.abs(z)) * 2.0**-23
            return np.where(x > 0, np.abs(value) * relative, 0.0)
    raise AssertionError(f"no WGSL accuracy for {node.op}")


@pytest.fixture(scope="module")
def wgpu_device():
    wgpu = pytest.importorskip("wgpu", reason="needs wgpu (pip install specshade[test])")
    import os

    if not os.path.exists(LAVAPIPE_ICD) and "VK_ICD_FILENAMES" not in os.environ:
        pytest.skip(
            f"no Vulkan driver: Mesa's lavapipe ({LAVAPIPE_ICD}) is missing "
            f"(apt-get install mesa-vulkan-drivers)"
        )
    adapter = wgpu.gpu.request_adapter_sync(power_preference="high-performance")
    if adapter is None:
        pytest.skip("wgpu found no adapter although a Vulkan driver is installed")
    return wgpu, adapter.request_device_sync()


def _wgsl_run(wgpu, device, source: str, t: np.ndarray) -> np.ndarray:
    module = device.create_shader_module(code=source + _WGSL_MAIN)
    pipeline = device.create_compute_pipeline(
        layout="auto", compute={"module": module, "entry_point": "main"}
    )
    usage = wgpu.BufferUsage
    inputs = device.create_buffer_with_data(data=t, usage=usage.STORAGE)
    outputs = device.create_buffer(size=t.nbytes, usage=usage.STORAGE | usage.COPY_SRC)
    group = device.create_bind_group(
        layout=pipeline.get_bind_group_layout(0),
        entries=[
            {"binding": 0, "resource": {"buffer": inputs}},
            {"binding": 1, "resource": {"buffer": outputs}},
        ],
    )
    return wgsl_dispatch(device, pipeline, group, t.size, outputs)


def wgsl_dispatch(device, pipeline, group, size: int, outputs) -> np.ndarray:
    """One compute pass of ``pipeline`` over ``size`` values (workgroups of 64), read back."""
    encoder = device.create_command_encoder()
    compute = encoder.begin_compute_pass()
    compute.set_pipeline(pipeline)
    compute.set_bind_group(0, group)
    compute.dispatch_workgroups(-(-size // 64))
    compute.end()
    device.queue.submit([encoder.finish()])
    return np.frombuffer(device.queue.read_buffer(outputs), dtype=np.float32).copy()


# lut with a table of 128 samples: lavapipe (LLVM 15) takes minutes to compile the default
# 1024-entry constant array indexed at run time (243 s here; 9.5 s for 256 entries, 2.9 s
# for 128), a cost of this driver's compiler, paid once per shader.
def _wgsl_envelope(graph, t):
    uncertain = [node for node in graph.nodes if node.op in TRANSCENDENTAL + ("divide", "sqrt")]
    return envelope(graph, t, wgsl_error, uncertain)


WGSL_CASES = [
    (method, n, {"samples": 128} if method == "lut" else {})
    for method, n in CASES
    if n in (1, 7.5, 64, 256)
]


@pytest.mark.slow
def test_wgsl_runs_on_lavapipe(wgpu_device):
    wgpu, device = wgpu_device
    large = cosines(1 << 20, seed=11)
    agreement = {}
    for method, n, options in WGSL_CASES:
        t = large
        started = time.perf_counter()
        got = _wgsl_run(wgpu, device, shader_source(method, n, language="wgsl", **options), t)
        graph = trace_method(method, n, **options)
        expected = specshade.specular(t, n, method=method, backend="numpy", **options)
        differ = got.view(np.uint32) != expected.view(np.uint32)
        if not differ.any():
            agreement[(method, n)] = "bit-identical"
            continue
        # NaN t: WGSL may assume there is none; lavapipe does not, and gives 0 (checked here).
        t, got, expected = t[differ], got[differ], expected[differ]
        _assert_inside(
            graph, got, expected, t, *_wgsl_envelope(graph, t), slack=WGSL_ROUNDING_SLACK
        )
        agreement[(method, n)] = _agreement(differ.mean(), got, expected) + (
            f" [{time.perf_counter() - started:.1f} s]"
        )
    print("\nWGSL on lavapipe: " + "; ".join(f"{m} {n:g}: {a}" for (m, n), a in agreement.items()))


# ---------------------------------------------------------------------------------------------
# A method the emitters have never heard of.


def toy_formula(t, a, edge):
    """$t^2/(a - t)$ above ``edge``, else $\\sqrt{t}/8$: uses + - * /, sqrt, maximum and
    where_less, nothing that any emitter special-cases."""
    rational = t * t / (a - t)
    root = np.sqrt(t) * 0.125
    return np.maximum(where_less(t, edge, root, rational), 0.0)


@pytest.fixture()
def toy_method(monkeypatch):
    record = LobeMethod(
        name="toy-rational",
        formula=r"t^2 / (a - t)",
        reference="a test formula",
        monotonic=False,
        options={},
        prepare=lambda n: Prepared(toy_formula, (1.0 + 1.0 / n, 0.25), {"a": 1.0 + 1.0 / n}),
        description="test",
    )
    monkeypatch.setitem(lobes.METHODS, record.name, record)
    monkeypatch.setitem(lobes._LOOKUP, "toyrational", record.name)
    lobes._prepare_cached.cache_clear()
    yield record.name
    lobes._prepare_cached.cache_clear()


@pytest.mark.slow
def test_a_new_formula_compiles_everywhere(toy_method, tmp_path):
    sources = {
        (language, version): shader_source(toy_method, 3.0, language=language, version=version)
        for language in LANGUAGES
        for version in VERSIONS[language]
    }
    assert all("spec_lobe" in source for source in sources.values())
    if _has("cc"):
        run = _build([sources[("c", "c99")]], ["cc", "-std=c99", "-x", "c"], ".c", tmp_path)
        expected = _reference(toy_method, 3.0)
        np.testing.assert_array_equal(run(0, COSINES).view(np.uint32), expected.view(np.uint32))
    if _has("glslangValidator") and _has("spirv-val"):
        for version in VERSIONS["glsl"]:
            head, main = _GLSL_SHADER[version]
            shader = (
                head + _renamed(sources[("glsl", version)], 0) + main.format(total="lobe_0(v_t)")
            )
            path = tmp_path / f"toy{version.replace(' ', '')}.frag"
            path.write_text(shader)
            _run(["glslangValidator", path.name], tmp_path)
        hlsl = sources[("hlsl", "6_0")] + (
            "\nfloat4 main(float t : TEXCOORD0) : SV_Target { return spec_lobe(t); }\n"
        )
        (tmp_path / "toy.hlsl").write_text(hlsl)
        _hlsl_to_spirv("toy.hlsl", tmp_path)
    if _has("g++"):
        path = tmp_path / "toy.metal.cpp"
        path.write_text(METAL_STAND_INS + sources[("metal", None)])
        _run(
            ["g++", "-std=c++14", "-fsyntax-only", "-Wall", "-Werror", "-x", "c++", path.name],
            tmp_path,
        )


@pytest.mark.slow
def test_wgsl_fma_and_a_new_formula_run_on_lavapipe(toy_method, wgpu_device):
    wgpu, device = wgpu_device
    t = cosines(1 << 16, seed=5)
    checks = [(toy_method, 3.0, False), ("chebyshev", 64, True), ("pow2-schlick", 64, True)]
    for method, n, fma in checks:
        source = shader_source(method, n, language="wgsl", fma=fma)
        assert ("fma(" in source) == fma
        got = _wgsl_run(wgpu, device, source, t)
        graph = trace_method(method, n)
        if fma:
            graph = fuse_multiply_add(graph)
        expected = evaluate(graph, t)
        differ = got.view(np.uint32) != expected.view(np.uint32)
        if differ.any():
            _assert_inside(
                graph,
                got[differ],
                expected[differ],
                t[differ],
                *_wgsl_envelope(graph, t[differ]),
                slack=WGSL_ROUNDING_SLACK,
            )


def every_function_formula(t, scale):
    """Each ufunc a graph can hold that no registered method uses, in one formula."""
    a = np.exp2(t * scale) + np.log2(t + 1.0) + np.rint(t * 4.0) * 0.25
    b = np.arctan(t) + np.sin(t) + np.exp(t) * np.log(t + 2.0) + np.square(t)
    c = np.reciprocal(t + 1.0) + np.fmax(t, 0.5) - np.fmin(t, 0.25) - t
    return a * 0.0625 + b * 0.125 + c * 0.25


@pytest.mark.slow
def test_every_operation_compiles_in_every_language(tmp_path):
    graph = trace(Prepared(every_function_formula, (0.5,), {}), method="every-function")
    used = {node.op for node in graph.nodes}
    assert {
        "exp2",
        "log2",
        "rint",
        "arctan",
        "sin",
        "exp",
        "log",
        "square",
        "reciprocal",
        "fmax",
        "fmin",
    } <= used
    sources = {}
    for language in LANGUAGES:
        for version in VERSIONS[language]:
            target = language_for(language, version)
            if (language, version) == ("glsl", "100"):
                with pytest.raises(ValueError, match="roundEven"):
                    emit(graph, target)
                continue
            sources[(language, version)] = emit(graph, target)
    # Seven transcendental functions at once: too many for an exact envelope, so a loose
    # comparison; it shows each is written as the function it is (sin for sin, ...).
    t = COSINES
    expected = evaluate(graph, t)
    if _has("cc"):
        run = _build([sources[("c", "c99")]], ["cc", "-std=c99", "-x", "c"], ".c", tmp_path)
        np.testing.assert_allclose(run(0, t), expected, rtol=2e-6, atol=2e-7)
    if _has("glslangValidator") and _has("spirv-val"):
        for version in ("300 es", "330", "450"):
            head, main = _GLSL_SHADER[version]
            path = tmp_path / f"every{version.replace(' ', '')}.frag"
            path.write_text(
                head + _renamed(sources[("glsl", version)], 0) + main.format(total="lobe_0(v_t)")
            )
            _run(["glslangValidator", path.name], tmp_path)
        (tmp_path / "every.hlsl").write_text(
            sources[("hlsl", "6_0")]
            + ("\nfloat4 main(float t : TEXCOORD0) : SV_Target { return spec_lobe(t); }\n")
        )
        _hlsl_to_spirv("every.hlsl", tmp_path)
    if _has("g++"):
        metal = _build(
            [sources[("metal", None)]],
            ["g++", "-std=c++14", "-x", "c++"],
            ".metal.cpp",
            tmp_path,
            prelude=METAL_STAND_INS,
        )
        np.testing.assert_allclose(metal(0, t), expected, rtol=2e-6, atol=2e-7)
    try:
        import wgpu  # noqa: F401
    except ImportError:
        return
    import wgpu as gpu

    adapter = gpu.gpu.request_adapter_sync(power_preference="high-performance")
    if adapter is not None:
        device = adapter.request_device_sync()
        got = _wgsl_run(gpu, device, sources[("wgsl", None)], t)
        # WGSL allows these functions errors of thousands of ulps: looser still.
        np.testing.assert_allclose(got, expected, rtol=1e-3, atol=1e-4)
