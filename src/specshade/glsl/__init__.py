"""GLSL export of every lobe method: the traced formula as a shader function.

* :func:`glsl_function` returns the code of ``float spec_lobe(float t)`` (or, with
  ``uniform=True``, ``float spec_lobe(float t, float n)``) with the constants baked in;
  :func:`export_lobe` returns it with what a renderer must bind (:class:`GLSLLobe`).
* :mod:`~specshade.glsl.export` says what GLSL adds to the code that
  :mod:`specshade.codegen` prints for every language: the lookup table's texture, the
  cross-product form of $1 - N\\cdot H$, the angle's polynomial, precision qualifiers.
* :mod:`~specshade.glsl.half` evaluates the same graph in fp16 (mediump), op by op.

>>> from specshade.glsl import glsl_function
>>> print(glsl_function("schlick", 8), end="")
// specshade schlick, n = 8: t / (n - n t + t)
// float32 operations in the order of specshade.specular(..., backend='numpy').
// t = N.H: negative or NaN gives 0, above 1 counts as 1; the result is in [0, 1].
// GLSL 3.30 core.
// max relative error 9.11 % on the epicenter t^n >= 0.6
<BLANKLINE>
float spec_lobe(float t)
{
    float v1 = t > 0.0 ? t : 0.0;
    float x = v1 < 1.0 ? v1 : 1.0;
    float y = x / (1.0 + (7.0 * (1.0 - x)));
    return t >= 0.0 ? clamp(y, 0.0, 1.0) : 0.0;
}
"""

from __future__ import annotations

from .export import (
    ARCCOS_MODES,
    LUT_STORAGES,
    ONE_MINUS_T_FORMS,
    PRECISIONS,
    UNIFORM_SQUARINGS,
    GLSLLobe,
    export_lobe,
    glsl_arccos,
    glsl_float,
    glsl_function,
)

__all__ = [
    "ARCCOS_MODES",
    "GLSLLobe",
    "LUT_STORAGES",
    "ONE_MINUS_T_FORMS",
    "PRECISIONS",
    "UNIFORM_SQUARINGS",
    "export_lobe",
    "glsl_arccos",
    "glsl_float",
    "glsl_function",
]
