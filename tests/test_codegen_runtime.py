"""The run-time exponent (``uniform=True``) in every language, against numpy.

The reference is the method record's run-time form run directly on numpy arrays (the
formula and its ``arguments(n)``), which the traced graph must replay bit for bit; the
compiled code is then held to the graph as the fixed-``n`` code is (tests/test_codegen.py):
bit for bit where no transcendental function is involved, inside the envelope of the
library's stated errors elsewhere.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import specshade
from specshade import lobes, shader_source
from specshade._validation import clamp_cosine
from specshade.codegen import LANGUAGES, VERSIONS, trace_runtime
from specshade.codegen.evaluate import envelope, evaluate, ulp_envelope
from specshade.codegen.trace import TRANSCENDENTAL
from specshade.lobes import LobeMethod, Prepared, RuntimeForm
from test_codegen import (
    _GLSL_SHADER,
    C_LIBRARY_ULPS,
    METAL_STAND_INS,
    WGSL_ROUNDING_SLACK,
    _agreement,
    _build,
    _has,
    _hlsl_to_spirv,
    _renamed,
    _run,
    cosines,
    toy_formula,
    wgpu_device,  # noqa: F401, F811 - a fixture
    wgsl_dispatch,
)

# Small tables keep the constant arrays that C, HLSL and GLSL 'array' storage bake in short.
RUNTIME_OPTIONS = {"lut": {"samples": 16}}
RUNTIME_CASES = [
    (method, RUNTIME_OPTIONS.get(method, {}))
    for method in specshade.method_names()
    if specshade.get_method(method).runtime is not None
]
# Every method has a run-time form (the shader exports promise it for each).
WITH_RUNTIME = set(specshade.method_names())
EXPONENTS = np.array(
    [
        1.0,
        1.5,
        2.0,
        3.0,
        7.5,
        16.0,
        63.0,
        64.0,
        100.25,
        255.5,
        256.0,
        512.0,
        1000.0,
        1024.0,
        0.5,
        2000.0,
        np.nan,
        -3.0,
        np.inf,
    ],
    dtype=np.float32,
)
T = cosines(1 << 13, seed=3)
T_GRID, N_GRID = (a.ravel() for a in np.meshgrid(T, EXPONENTS))


def _direct(method, options, t, n):
    """The run-time form on numpy float32 arrays, without the tracer."""
    record = specshade.get_method(method)
    form = record.runtime(**options)
    low, high = record.n_range
    t = np.asarray(t, dtype=np.float32)
    n = np.asarray(n, dtype=np.float32)
    with np.errstate(all="ignore"):
        exponent = np.fmin(np.fmax(n, np.float32(low)), np.float32(high))
        y = np.asarray(form.formula(clamp_cosine(t), *form.arguments(exponent)))
        y = np.broadcast_to(y, t.shape).astype(np.float32)
        return np.where(t >= 0.0, np.clip(y, 0.0, 1.0), 0.0).astype(np.float32)


def test_methods_without_a_runtime_form_say_so():
    assert WITH_RUNTIME <= {method for method, _ in RUNTIME_CASES}
    for method in specshade.method_names():
        if specshade.get_method(method).runtime is None:
            with pytest.raises(ValueError, match="no form with a run-time n"):
                shader_source(method, language="c", uniform=True)


@pytest.mark.parametrize(("method", "options"), RUNTIME_CASES)
def test_runtime_graph_replays_the_numpy_form_bit_for_bit(method, options):
    graph = trace_runtime(method, **options)
    assert [node.value for node in graph.inputs] == ["t", "n"] and graph.n is None
    got = evaluate(graph, T_GRID, n=N_GRID)
    expected = _direct(method, options, T_GRID, N_GRID)
    np.testing.assert_array_equal(got.view(np.uint32), expected.view(np.uint32))
    assert not np.isnan(got).any()


# Where the constants of a run-time n are those of a fixed n, computed in float32 rather
# than float64: the lobe agrees with specular() to a few float32 roundings of 1 (times 2^j
# where squarings follow, and the angle's amplification through arccos near 1).
SAME_CONSTANTS = {
    "exact": 2e-4,
    "schlick": 1e-6,
    "lyon": 1e-5,
    "power-angle": 2e-4,
    "kuijk-blake": 1e-5,
    "taylor": 1e-4,
    "lut": 1e-6,
}


@pytest.mark.parametrize("method", sorted(SAME_CONSTANTS))
def test_runtime_lobe_is_the_fixed_n_lobe_where_the_constants_are_closed_forms(method):
    graph = trace_runtime(method)
    t = np.linspace(0.0, 1.0, 2001, dtype=np.float32)
    high = specshade.get_method(method).n_range[1]
    for n in (1.0, 2.0, 5.0, 37.5, 64.0, 200.0, high):
        got = evaluate(graph, t, n=n).astype(np.float64)
        expected = specshade.specular(t, n, method=method).astype(np.float64)
        assert np.max(np.abs(got - expected)) <= SAME_CONSTANTS[method], n


@pytest.mark.parametrize(
    ("method", "squarings"), [("scaled-schlick", None), ("pow2-schlick", 2), ("pow2-linear", 4)]
)
def test_fitted_runtime_lobe_keeps_the_error_its_comment_states(method, squarings):
    from specshade.fitting.runtime import parameter_fit

    options = {} if squarings is None else {"squarings": squarings}
    fit = parameter_fit(method, squarings)
    code = shader_source(method, language="c", uniform=True, **options)
    assert f"{100 * fit.max_lobe_error:.3f} %" in code
    graph = trace_runtime(method, **options)
    for n in (1.0, 3.0, 64.0, 300.0, 1024.0):
        t = np.float32(0.6 ** (1.0 / n)) + (1 - np.float32(0.6 ** (1.0 / n))) * np.linspace(
            0.0, 1.0, 3001, dtype=np.float32
        )
        got = evaluate(graph, t, n=n).astype(np.float64)
        exact = t.astype(np.float64) ** n
        slack = 2 ** (squarings or 0) * 16 * 2.0**-24
        assert np.max(np.abs(got / exact - 1.0)) <= fit.max_lobe_error + slack, n


def test_runtime_refusals_name_the_option():
    with pytest.raises(ValueError, match="depends on n"):
        trace_runtime("pow2-schlick", k=2.0, squarings=1)
    with pytest.raises(ValueError, match="epicenter 0.6"):
        trace_runtime("scaled-schlick", epicenter=0.7)
    with pytest.raises(ValueError, match="option squarings"):
        trace_runtime("pow2-linear", target_error=0.01)
    with pytest.raises(ValueError, match=r"outside \[0, 5\]"):
        trace_runtime("pow2-linear", squarings=6)
    with pytest.raises(ValueError, match="does not accept"):
        trace_runtime("schlick", squarings=2)
    with pytest.raises(ValueError, match=r"outside \[2, 65536\]"):
        trace_runtime("lut", samples=1 << 17)
    with pytest.raises(ValueError, match="n=None"):
        shader_source("exact", 8, language="c", uniform=True)
    with pytest.raises(ValueError, match="uniform"):
        shader_source("exact", None, language="c", uniform="yes")
    with pytest.raises(ValueError, match="takes a run-time n"):
        evaluate(trace_runtime("exact"), T)


# ---------------------------------------------------------------------------------------------
# Compiled.


def _build_pairs(sources, compiler, suffix, directory, prelude=""):
    """The library of ``sources`` taking ``(t, n)`` pairs (see ``test_codegen._build``)."""
    return _build(sources, compiler, suffix, directory, prelude, arity=2)


def _check(graph, got, expected, t, n) -> str:
    differ = got.view(np.uint32) != expected.view(np.uint32)
    if not differ.any():
        return "bit-identical"
    uncertain = {node: C_LIBRARY_ULPS for node in graph.nodes if node.op in TRANSCENDENTAL}
    assert uncertain, f"{graph.method}: {differ.sum()} values differ without a transcendental"
    slack = 0.0
    if len(uncertain) <= 2:  # every combination of ulp steps: an exact bound
        low, high = ulp_envelope(graph, t[differ], uncertain, n=n[differ])
    else:  # the corners of the stated errors, and the roundings downstream of them
        low, high = envelope(
            graph,
            t[differ],
            lambda node, value, operands: (
                C_LIBRARY_ULPS * (np.spacing(np.abs(value.astype(np.float32))).astype(np.float64))
            ),
            list(uncertain),
            n=n[differ],
        )
        slack = 2.0**-23 * 4 * 2**5
    inside = (got[differ] >= low - slack) & (got[differ] <= high + slack)
    assert inside.all(), (graph.method, t[differ][~inside][:3], n[differ][~inside][:3])
    return _agreement(differ.mean(), got[differ], expected[differ])


@pytest.fixture(scope="module")
def runtime_c(tmp_path_factory):
    if not _has("cc"):
        pytest.skip("needs a C compiler (cc)")
    sources = [shader_source(m, language="c", uniform=True, **o) for m, o in RUNTIME_CASES]
    return sources, _build_pairs(
        sources,
        ["cc", "-std=c99", "-pedantic", "-x", "c"],
        ".c",
        tmp_path_factory.mktemp("runtime-c"),
    )


@pytest.mark.slow
def test_runtime_c_matches_numpy(runtime_c):
    _, run = runtime_c
    agreement = {}
    for k, (method, options) in enumerate(RUNTIME_CASES):
        graph = trace_runtime(method, **options)
        got = run(k, T_GRID, N_GRID)
        agreement[method] = _check(graph, got, evaluate(graph, T_GRID, n=N_GRID), T_GRID, N_GRID)
    print("\nC, run-time n: " + "; ".join(f"{m}: {a}" for m, a in agreement.items()))
    exact = {m for m, a in agreement.items() if a == "bit-identical"}
    # chebyshev computes its interval from exp2 and log2 at run time: not among them.
    assert {
        "schlick",
        "scaled-schlick",
        "pow2-schlick",
        "pow2-linear",
        "lyon",
        "lut",
        "pow2-poly",
        "pow2-rational",
    } <= exact


@pytest.mark.slow
@pytest.mark.skipif(not _has("g++"), reason="needs g++")
def test_runtime_cpp_and_metal_agree_with_c(runtime_c, tmp_path):
    sources, c = runtime_c
    cpp = _build_pairs(sources, ["g++", "-std=c++11", "-x", "c++"], ".cpp", tmp_path)
    metal_sources = [
        shader_source(m, language="metal", uniform=True, **o) for m, o in RUNTIME_CASES
    ]
    metal = _build_pairs(
        metal_sources,
        ["g++", "-std=c++14", "-x", "c++"],
        ".metal.cpp",
        tmp_path,
        prelude=METAL_STAND_INS,
    )
    for k, case in enumerate(RUNTIME_CASES):
        expected = c(k, T_GRID, N_GRID)
        np.testing.assert_array_equal(
            cpp(k, T_GRID, N_GRID).view(np.uint32), expected.view(np.uint32), err_msg=str(case)
        )
        np.testing.assert_array_equal(metal(k, T_GRID, N_GRID), expected, err_msg=str(case))


@pytest.mark.slow
@pytest.mark.skipif(
    not _has("glslangValidator") or not _has("spirv-val"),
    reason="needs glslang-tools and spirv-tools",
)
@pytest.mark.parametrize("version", VERSIONS["glsl"])
def test_runtime_glsl_compiles(version, tmp_path):
    head, main = _GLSL_SHADER[version]
    head = (
        head.replace("float v_t;", "float v_t;\nuniform float u_n;")
        if version in ("100", "300 es")
        else head.replace("in float v_t;", "in float v_t;\nlayout(location = 1) in float v_n;")
    )
    exponent = "u_n" if version in ("100", "300 es") else "v_n"
    functions, calls = [], []
    for k, (method, options) in enumerate(RUNTIME_CASES):
        if version == "100" and trace_runtime(method, **options).tables():
            with pytest.raises(ValueError, match="'300 es'"):
                shader_source(method, language="glsl", version=version, uniform=True, **options)
            continue
        source = shader_source(method, language="glsl", version=version, uniform=True, **options)
        functions.append(_renamed(source, k))
        calls.append(f"lobe_{k}(v_t, {exponent})")
    (tmp_path / "runtime.frag").write_text(
        head + "\n".join(functions) + main.format(total=" + ".join(calls))
    )
    _run(["glslangValidator", "runtime.frag"], tmp_path)
    if version in ("330", "450"):
        flag, environment = ("-V", "vulkan1.0") if version == "450" else ("-G", "opengl4.5")
        _run(["glslangValidator", flag, "-o", "runtime.spv", "runtime.frag"], tmp_path)
        _run(["spirv-val", "--target-env", environment, "runtime.spv"], tmp_path)


@pytest.mark.slow
@pytest.mark.skipif(
    not _has("glslangValidator") or not _has("spirv-val"),
    reason="needs glslang-tools and spirv-tools",
)
def test_runtime_hlsl_compiles_to_valid_spirv(tmp_path):
    functions = [
        _renamed(shader_source(m, language="hlsl", uniform=True, **o), k)
        for k, (m, o) in enumerate(RUNTIME_CASES)
    ]
    total = " + ".join(f"lobe_{k}(t, n)" for k in range(len(RUNTIME_CASES)))
    main = (
        f"\nfloat4 main(float t : TEXCOORD0, float n : TEXCOORD1) : SV_Target\n{{\n"
        f"    return float4({total}, 0.0f, 0.0f, 1.0f);\n}}\n"
    )
    (tmp_path / "runtime.hlsl").write_text("\n".join(functions) + main)
    _hlsl_to_spirv("runtime.hlsl", tmp_path)


_WGSL_PAIR_MAIN = """
@group(0) @binding(0) var<storage, read> cosines: array<f32>;
@group(0) @binding(1) var<storage, read> exponents: array<f32>;
@group(0) @binding(2) var<storage, read_write> lobes: array<f32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x < arrayLength(&cosines)) {
        lobes[id.x] = spec_lobe(cosines[id.x], exponents[id.x]);
    }
}
"""


# lavapipe compiles a table indexed at run time slowly: spherical-gaussian's 1024 entries in
# about 24 s (292 s while the table was a `const` array), lut's 4096 (16 samples) or
# pow2-poly's 4096 to 5120 in minutes each, and pow2-rational's 3072 had not finished after
# ten minutes. Larger tables are validated by naga and not run.
WGSL_RUN_TABLE_ENTRIES = 1024


def _table_entries(method, options):
    return sum(table.value.size for table in trace_runtime(method, **options).tables())


WGSL_RUN_CASES = [c for c in RUNTIME_CASES if _table_entries(*c) <= WGSL_RUN_TABLE_ENTRIES]
WGSL_VALIDATE_CASES = [c for c in RUNTIME_CASES if c not in WGSL_RUN_CASES]


@pytest.mark.slow
@pytest.mark.parametrize(("method", "options"), WGSL_VALIDATE_CASES)
def test_runtime_wgsl_with_a_large_table_is_valid_for_naga(wgpu_device, method, options):  # noqa: F811
    wgpu, device = wgpu_device
    source = shader_source(method, language="wgsl", uniform=True, **options) + _WGSL_PAIR_MAIN
    module = device.create_shader_module(code=source)  # naga validates
    pipeline = device.create_compute_pipeline(
        layout="auto", compute={"module": module, "entry_point": "main"}
    )
    assert pipeline.get_bind_group_layout(0) is not None
    # The control: naga refuses the same shader with a table one entry short.
    size = int(re.search(r"array<f32, (\d+)>", source).group(1))
    short = source.replace(f"array<f32, {size}>", f"array<f32, {size + 1}>", 2)
    with pytest.raises(Exception, match=r"(?i)valid|error|expected"):
        device.create_shader_module(code=short)


@pytest.mark.slow
@pytest.mark.parametrize(("method", "options"), WGSL_RUN_CASES)
def test_runtime_wgsl_runs_on_lavapipe(wgpu_device, method, options):  # noqa: F811
    wgpu, device = wgpu_device
    usage = wgpu.BufferUsage
    finite = np.isfinite(N_GRID)  # WGSL may assume no NaN or infinity in n
    t, n = T_GRID[finite], N_GRID[finite]
    source = shader_source(method, language="wgsl", uniform=True, **options)
    module = device.create_shader_module(code=source + _WGSL_PAIR_MAIN)  # naga validates
    graph = trace_runtime(method, **options)
    pipeline = device.create_compute_pipeline(
        layout="auto", compute={"module": module, "entry_point": "main"}
    )
    buffers = [device.create_buffer_with_data(data=a, usage=usage.STORAGE) for a in (t, n)]
    out = device.create_buffer(size=t.nbytes, usage=usage.STORAGE | usage.COPY_SRC)
    group = device.create_bind_group(
        layout=pipeline.get_bind_group_layout(0),
        entries=[{"binding": i, "resource": {"buffer": b}} for i, b in enumerate(buffers + [out])],
    )
    got = wgsl_dispatch(device, pipeline, group, t.size, out)
    assert got.shape == t.shape and np.isfinite(got).all()
    expected = evaluate(graph, t, n=n)
    differ = got.view(np.uint32) != expected.view(np.uint32)
    if differ.any():
        uncertain = [
            node for node in graph.nodes if node.op in TRANSCENDENTAL + ("divide", "sqrt")
        ]
        if len(uncertain) <= 6:
            from test_codegen import wgsl_error

            low, high = envelope(graph, t[differ], wgsl_error, uncertain, n=n[differ])
            bad = (got[differ] < low - WGSL_ROUNDING_SLACK) | (
                got[differ] > high + WGSL_ROUNDING_SLACK
            )
            assert not bad.any(), (method, t[differ][bad][:3], n[differ][bad][:3])
        else:  # too many uncertain values for the envelope's corners: a loose bound
            assert np.abs(got - expected).max() <= 1e-3, method
    agreement = (
        "bit-identical"
        if not differ.any()
        else _agreement(differ.mean(), got[differ], expected[differ])
    )
    print(f"\nWGSL, run-time n, {method}: {agreement}")


# ---------------------------------------------------------------------------------------------
# A new method with a run-time form: every language, no exporter touched.


@pytest.fixture()
def toy_runtime_method(monkeypatch):
    def arguments(n):
        return (1.0 + 1.0 / n, 0.25)

    record = LobeMethod(
        name="toy-rational",
        formula=r"t^2 / (a - t)",
        reference="a test formula",
        monotonic=False,
        options={},
        prepare=lambda n: Prepared(toy_formula, arguments(n), {}),
        description="test",
        runtime=lambda: RuntimeForm(toy_formula, arguments, {}, ("a = 1 + 1/n.",)),
    )
    monkeypatch.setitem(lobes.METHODS, record.name, record)
    monkeypatch.setitem(lobes._LOOKUP, "toyrational", record.name)
    lobes._prepare_cached.cache_clear()
    yield record.name
    lobes._prepare_cached.cache_clear()


@pytest.mark.slow
def test_a_new_runtime_formula_compiles_everywhere(toy_runtime_method, tmp_path):
    from specshade.glsl import export_lobe

    for language in LANGUAGES:
        for version in VERSIONS[language]:
            source = shader_source(
                toy_runtime_method, language=language, version=version, uniform=True
            )
            assert "a = 1 + 1/n." in source
    lobe = export_lobe(toy_runtime_method, uniform=True, one_minus_t="cross")
    assert "spec_lobe_nh(vec3 N, vec3 H, float n)" in lobe.code
    if _has("cc"):
        run = _build_pairs(
            [shader_source(toy_runtime_method, language="c", uniform=True)],
            ["cc", "-std=c99", "-x", "c"],
            ".c",
            tmp_path,
        )
        graph = trace_runtime(toy_runtime_method)
        expected = _direct(toy_runtime_method, {}, T_GRID, N_GRID)
        np.testing.assert_array_equal(evaluate(graph, T_GRID, n=N_GRID), expected)
        np.testing.assert_array_equal(run(0, T_GRID, N_GRID), expected)
