"""Tests of ``specshade shader``: shader code of any method in any language, from the CLI.

The code itself is proven by real compilers in ``test_codegen.py``; here the command is held
to the library call and, for C, compiled by the system compiler and run against numpy.
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess

import numpy as np
import pytest

from specshade import specular
from specshade.codegen import LANGUAGES, shader_source
from test_cli import assert_one_line_error, run_main


@pytest.mark.parametrize("language", LANGUAGES)
def test_the_command_prints_the_library_code(language):
    status, stdout, stderr = run_main(
        "shader", "--lang", language, "--method", "pow2-schlick", "--n", "64"
    )
    assert status == 0, stderr
    assert stdout == shader_source("pow2-schlick", 64, language=language)


@pytest.mark.parametrize(
    "language, version", [("glsl", "100"), ("glsl", "300 es"), ("glsl", "450"), ("hlsl", "5_0")]
)
def test_versions_and_aliases(language, version):
    status, stdout, _ = run_main(
        "shader",
        "--lang",
        language.upper(),
        "--version",
        version,
        "--method",
        "schlick",
        "--n",
        "8",
    )
    assert status == 0
    assert stdout == shader_source("schlick", 8, language=language, version=version)
    status, stdout, _ = run_main("shader", "--lang", "msl", "--method", "schlick", "--n", "8")
    assert status == 0 and stdout == shader_source("schlick", 8, language="metal")


@pytest.mark.parametrize("language", LANGUAGES)
def test_uniform_prints_the_run_time_function(language):
    status, stdout, stderr = run_main(
        "shader",
        "--lang",
        language,
        "--method",
        "pow2-linear",
        "--uniform",
        "--option",
        "squarings=2",
    )
    assert status == 0, stderr
    assert stdout == shader_source("pow2-linear", language=language, uniform=True, squarings=2)
    assert "run-time n" in stdout


def test_glsl_shorthand_takes_a_version():
    from specshade.glsl import glsl_function

    status, stdout, stderr = run_main(
        "glsl", "--method", "taylor", "--n", "8", "--version", "450", "--option", "terms=4"
    )
    assert status == 0, stderr
    assert stdout == glsl_function("taylor", 8, terms=4, version="450")
    assert "precise float" in stdout
    status, _, stderr = run_main("glsl", "--method", "schlick", "--n", "8", "--version", "460")
    assert "valid versions are" in assert_one_line_error(status, stderr)


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler here")
def test_the_written_c_compiles_and_agrees_with_numpy_bit_for_bit(tmp_path):
    source = tmp_path / "lobe.c"
    status, stdout, stderr = run_main(
        "shader",
        "--lang",
        "c",
        "--method",
        "pow2-schlick",
        "--n",
        "100",
        "--option",
        "squarings=4",
        "--out",
        source,
    )
    assert status == 0, stderr
    assert source.exists() and str(source) in stdout
    wrapper = tmp_path / "wrapper.c"
    wrapper.write_text(
        '#include "lobe.c"\n'
        "void lobe_all(const float *t, float *y, int n)\n"
        "{ for (int i = 0; i < n; ++i) y[i] = spec_lobe(t[i]); }\n"
    )
    library = tmp_path / "liblobe.so"
    subprocess.run(
        [
            "cc",
            "-O2",
            "-std=c99",
            "-ffp-contract=off",
            "-fno-fast-math",
            "-shared",
            "-fPIC",
            "-o",
            library,
            wrapper,
        ],
        check=True,
    )
    lobe = ctypes.CDLL(str(library)).lobe_all
    t = np.concatenate(
        [
            np.linspace(-0.5, 1.5, 4001, dtype=np.float32),
            np.array([np.nan, np.inf, -np.inf, -0.0], dtype=np.float32),
        ]
    )
    y = np.empty_like(t)
    lobe(t.ctypes.data_as(ctypes.c_void_p), y.ctypes.data_as(ctypes.c_void_p), t.size)
    expected = specular(t, 100, method="pow2-schlick", backend="numpy", squarings=4)
    np.testing.assert_array_equal(y.view(np.uint32), expected.view(np.uint32))


@pytest.mark.parametrize(
    "args, fragment",
    [
        (("--lang", "fortran", "--method", "schlick", "--n", "8"), "valid languages are: c, glsl"),
        (
            ("--lang", "glsl", "--version", "460", "--method", "schlick", "--n", "8"),
            "valid versions are: '100', '300 es', '330', '450'",
        ),
        (("--lang", "wgsl", "--version", "1", "--method", "schlick", "--n", "8"), "no versions"),
        (("--lang", "glsl", "--version", "100", "--method", "lut", "--n", "8"), "'300 es'"),
        (("--lang", "c", "--method", "nope", "--n", "8"), "valid methods are"),
        (("--lang", "c", "--method", "schlick", "--n", "0"), "n = 0"),
        (("--lang", "c", "--method", "schlick", "--n", "1e400"), "n"),
        (
            ("--lang", "c", "--method", "schlick", "--n", "8", "--option", "k=2"),
            "accepted options",
        ),
        (
            ("--lang", "glsl", "--version", "330", "--fma", "--method", "schlick", "--n", "8"),
            "450",
        ),
        (("--lang", "c", "--method", "schlick", "--n", "8", "--uniform"), "not both"),
        (("--lang", "c", "--method", "schlick"), "--uniform"),
        (
            ("--lang", "c", "--method", "pow2-schlick", "--uniform", "--option", "k=2"),
            "depends on n",
        ),
    ],
)
def test_bad_arguments_get_one_line_and_write_nothing(args, fragment, tmp_path):
    out = tmp_path / "lobe.txt"
    status, _, stderr = run_main("shader", *args, "--out", out)
    line = assert_one_line_error(status, stderr)
    assert fragment in line, line
    assert not out.exists()
