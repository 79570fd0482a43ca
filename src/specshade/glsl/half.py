r"""The exported formulas in fp16 (mediump), emulated op by op with numpy's float16.

Desktop drivers (llvmpipe included) evaluate ``mediump`` in float32; mobile GPUs evaluate it
in IEEE half precision: 11 significant bits, largest value 65504. This module runs the
formula that the shader runs with every operation rounded to float16 (numpy rounds each
float16 ``+ - * /`` correctly; its transcendental functions are computed in float32 and
rounded, which is kinder than some hardware) and every constant rounded to float16, as a
mediump shader stores it.

Two ways to get the cosine are emulated (``inputs``):

``"vectors"`` (the default, what a shader does)
    $N$ and $H$ are unit vectors at angle $\theta$ (random orientation, fixed seed), each
    component rounded to fp16 as a mediump varying or uniform would be; $t = N \cdot H$ and,
    for ``one_minus_t="cross"``, $N \times H$ and $\lVert N\times H\rVert^2/(1 + t)$ are
    computed in fp16.
``"cosine"``
    $t = \cos\theta$ rounded once to fp16, the best a mediump ``t`` can be.

The error is the relative error $f_{16}/\cos^n\theta - 1$ against the exact lobe in float64,
at the true angle, maximized over the epicenter $\cos^n\theta \ge 0.6$
(:func:`fp16_max_relative_error`).

Measured by :func:`fp16_error_table` (4097 angles): the max relative error on the epicenter,
in per cent; ``float64`` is the method's own error (its fit), ``vec`` the ``"vectors"`` inputs
and ``cos`` the ``"cosine"`` inputs, ``1-t`` the plain function on $t$ and ``nxh`` the
cross-product form (``spec_lobe_nh``); pow2 methods with $j = 3$, the policy's choice at
these $n$:

==============  =====  =======  =======  =======  =======  =======
method              n  float64  vec 1-t  vec nxh  cos 1-t  cos nxh
==============  =====  =======  =======  =======  =======  =======
exact               8        0     0.85     0.85     0.24     0.24
exact              64        0      6.4      6.4      1.6      1.6
exact             256        0       28       28      6.5      6.5
schlick            64       10       15       10       11       10
scaled-schlick     64      2.1      7.6      2.3      3.6      2.1
pow2-schlick       64     0.24      6.5      1.4      2.2     0.97
pow2-schlick      256     0.27       27      1.6      6.5        1
pow2-linear        64     0.25      6.5     0.78      1.9     0.58
pow2-linear       256     0.27       28        1      6.9     0.57
lyon               64      3.3      8.7      3.5      4.7      3.4
==============  =====  =======  =======  =======  =======  =======

Reading it: in fp16, $t$ near 1 is held to $2^{-12}$ at best, so $t^n$ moves by a relative
$n\,2^{-12}$ whatever the formula (6 % at $n = 256$, the ``cos 1-t`` column of ``exact``),
and mediump unit vectors, whose length is 1 only to about $2^{-11}$, shift $N\cdot H$ by
several times that (the ``vec`` columns): mediump $N\cdot H$ is unusable for a sharp
highlight. The cross-product form keeps $1 - t$ to its relative precision, and the lobes
written around it fall back to within about 1 % of their float64 error; what remains in the
pow2 methods is the rounding of the quotient (or base) near 1, which each squaring doubles.
``exact`` has no $1 - t$ to protect (``pow`` takes $t$). The test suite re-measures the
table.
"""

from __future__ import annotations

import numpy as np

from ..codegen.evaluate import evaluate
from ..defaults import EPICENTER
from ..selection.fit import fit
from .export import cross_form, glsl_graph

__all__ = [
    "FP16_TABLE_CASES",
    "fp16_error_table",
    "fp16_lobe",
    "fp16_max_relative_error",
]

HALF = np.float16
FP16_TABLE_CASES: tuple = (
    ("exact", 8.0, {}),
    ("exact", 64.0, {}),
    ("exact", 256.0, {}),
    ("schlick", 64.0, {}),
    ("scaled-schlick", 64.0, {}),
    ("pow2-schlick", 64.0, {"squarings": 3}),
    ("pow2-schlick", 256.0, {"squarings": 3}),
    ("pow2-linear", 64.0, {"squarings": 3}),
    ("pow2-linear", 256.0, {"squarings": 3}),
    ("lyon", 64.0, {}),
)


def _half_dot(a, b):
    return (a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]) + a[..., 2] * b[..., 2]


def _half_cross(a, b):
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


def _unit_pairs(theta: np.ndarray, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors ``N``, ``H`` (float64) at angles ``theta``, randomly oriented."""
    rng = np.random.default_rng(seed)
    normals = rng.normal(size=(theta.size, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    other = rng.normal(size=(theta.size, 3))
    other -= np.sum(other * normals, axis=1, keepdims=True) * normals
    other /= np.linalg.norm(other, axis=1, keepdims=True)
    halfways = np.cos(theta)[:, None] * normals + np.sin(theta)[:, None] * other
    return normals, halfways


def fp16_lobe(
    method: str,
    n,
    theta,
    *,
    one_minus_t: str = "direct",
    inputs: str = "vectors",
    seed: int = 1,
    arccos: str = "polynomial",
    **options,
) -> np.ndarray:
    """The lobe at angles ``theta`` as a mediump shader computes it (float16 result).

    The graph is the one :func:`specshade.glsl.export_lobe` prints, evaluated with every
    constant and operation in fp16 (:func:`specshade.codegen.evaluate.evaluate`).

    Parameters
    ----------
    method, n, **options
        As for :func:`specshade.specular`.
    theta
        Angles between $N$ and $H$, radians, in $[0, \\pi/2]$.
    one_minus_t
        ``"direct"`` (``spec_lobe(dot(N, H))``) or ``"cross"`` (``spec_lobe_nh(N, H)``;
        methods without $1 - t$ compute as ``"direct"``).
    inputs
        ``"vectors"`` or ``"cosine"`` (module notes).
    arccos
        As for :func:`specshade.glsl.export_lobe`.
    """
    if one_minus_t not in ("direct", "cross"):
        raise ValueError(f"one_minus_t = {one_minus_t!r} must be 'direct' or 'cross'")
    if inputs not in ("vectors", "cosine"):
        raise ValueError(f"inputs = {inputs!r} must be 'vectors' or 'cosine'")
    graph = glsl_graph(method, n, arccos=arccos, **options)
    crossed = cross_form(graph) if one_minus_t == "cross" else None
    theta = np.asarray(theta, dtype=np.float64).reshape(-1)
    with np.errstate(all="ignore"):
        if inputs == "cosine":
            t = np.cos(theta).astype(HALF)
            normals = halfways = None
        else:
            normals64, halfways64 = _unit_pairs(theta, seed)
            normals, halfways = normals64.astype(HALF), halfways64.astype(HALF)
            t = _half_dot(normals, halfways)
        if crossed is None:
            return evaluate(graph, t, dtype=HALF)
        if normals is None:  # from the cosine alone: |N x H|^2 = sin^2
            sine = np.sin(theta).astype(HALF)
            squared = sine * sine
        else:
            c = _half_cross(normals, halfways)
            squared = _half_dot(c, c)
        return evaluate(crossed, t, dtype=HALF, s=squared)


def fp16_max_relative_error(
    method: str,
    n,
    *,
    one_minus_t: str = "direct",
    inputs: str = "vectors",
    samples: int = 4097,
    epicenter: float = EPICENTER,
    **options,
) -> float:
    r"""Largest $|f_{16}(\theta)/\cos^n\theta - 1|$ on the epicenter $\cos^n\theta \ge$ 0.6."""
    n = float(n)
    theta_high = np.arccos(epicenter ** (1.0 / n))
    theta = np.linspace(0.0, theta_high, int(samples))
    lobe = fp16_lobe(method, n, theta, one_minus_t=one_minus_t, inputs=inputs, **options)
    exact = np.cos(theta) ** n
    return float(np.max(np.abs(lobe.astype(np.float64) / exact - 1.0)))


def fp16_error_table(cases=FP16_TABLE_CASES, inputs: str = "vectors") -> list[dict]:
    """The module's table: per case the float64 error of the method and the fp16 errors of
    the direct and the cross-product form, in per cent."""
    rows = []
    for method, n, options in cases:
        rows.append(
            {
                "method": method,
                "n": n,
                "options": dict(options),
                "float64": 100 * fit(method, n, **options).max_relative_error,
                "fp16_direct": 100 * fp16_max_relative_error(method, n, inputs=inputs, **options),
                "fp16_cross": 100
                * fp16_max_relative_error(
                    method, n, one_minus_t="cross", inputs=inputs, **options
                ),
            }
        )
    return rows
