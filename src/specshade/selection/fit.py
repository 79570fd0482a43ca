"""One method, by name, fitted for one exponent and measured on the epicenter: :func:`fit`.

It needs the method registry, so it sits above :mod:`specshade.lobes`; the fitter itself,
:mod:`specshade.fitting`, sits below the registry.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from .._validation import validate_epicenter, validate_exponent
from ..defaults import EPICENTER, MAX_ABSOLUTE_ERROR
from ..fitting.families import BOUND_RTOL
from ..fitting.minimax import error_extrema, is_monotonic, max_display_error, theta_of
from ..fitting.minimax import max_absolute_error as measured_absolute_error
from ..forms.base import thawed_value
from ..forms.families import check_bound_option
from ..lobes import get_method, prepare

__all__ = ["FitResult", "fit"]


@dataclass(frozen=True)
class FitResult:
    r"""What :func:`fit` found for one method and exponent.

    ``params`` and ``options`` are this result's own dictionaries: changing them changes
    nothing that :func:`fit`, :func:`specshade.specular` or the GLSL export computes later.

    Attributes
    ----------
    method : str
        The canonical method name.
    n : float
        The exponent, as validated (a float).
    epicenter : float
        The epicenter's lower bound $y_e$: the error was measured where $t^n \ge y_e$.
    params : dict
        The method's parameters for ``n`` (the fitted one included), by name.
    max_relative_error : float
        The largest $|f(t)/t^n - 1|$ on the epicenter.
    argmax_t : float
        The cosine $t$ at which that error is reached.
    argmax_theta : float
        The same point as an angle, $\arccos t$ in radians.
    overshoot : float
        The largest $f/t^n - 1$ on the epicenter, 0 where the lobe never exceeds $t^n$.
    undershoot : float
        The largest $1 - f/t^n$ on the epicenter, 0 where the lobe never falls below $t^n$.
    max_absolute_error : float
        The largest $|f(t) - t^n|$ on all of [0, 1], the lobe clamped to [0, 1] as
        :func:`specshade.specular` returns it (0.5/255 is 8-bit lossless in linear values).
    monotonic : bool
        Whether the lobe never rises as $t$ falls, checked on a dense grid of [0, 1].
    options : dict
        The options the method was prepared with (``epicenter`` left out).
    bound : float or None
        The bound on $|f - t^n|$ that the relative fit held (a fitted family under the
        relative criterion), else ``None``.
    max_display_error : float
        The largest difference on a display, in 8-bit sRGB steps, between the lobe and
        $t^n$ on [0, 1] (:func:`specshade.fitting.minimax.max_display_error`): the
        highlight alone on black; half a step is lossless on screen.
    """

    method: str
    n: float
    epicenter: float
    params: dict
    max_relative_error: float
    argmax_t: float
    argmax_theta: float
    overshoot: float
    undershoot: float
    max_absolute_error: float
    monotonic: bool
    options: dict = field(default_factory=dict)
    bound: float | None = None
    max_display_error: float = 0.0

    def to_dict(self) -> dict:
        return asdict(self)


def fit(
    method: str,
    n,
    epicenter: float = EPICENTER,
    *,
    max_absolute_error: float | None = MAX_ABSOLUTE_ERROR,
    **options,
) -> FitResult:
    r"""Fit ``method`` for exponent ``n`` and measure it on the epicenter $t^n \ge$ ``epicenter``.

    Methods with a free parameter (``scaled-schlick``'s ``a``, the ``k`` of ``pow2-schlick``
    and ``pow2-linear``) get its minimax value; for the others the documented parameters are
    used and measured. An option that fixes the free parameter is honoured.

    Parameters
    ----------
    method : str
        A method name, in any spelling that :func:`specshade.canonical_name` accepts.
    n : float
        Specular exponent, finite, within the method's range (most: [1, 1024]).
    epicenter : float, default 0.6
        The epicenter's lower bound $y_e$, in [1e-10, 1): the error is measured where
        $t^n \ge y_e$. Methods that take an ``epicenter`` option are also fitted there.
    max_absolute_error : float or None, default 1/255
        For the fitted families (``pow2-poly``, ``pow2-rational``,
        ``spherical-gaussian``) under the relative criterion: the fit minimizes the
        relative error on the epicenter subject to $|f - t^n| \le$ this on all of
        [0, 1]; ``None`` for no bound. Other methods and the absolute criterion ignore it.
    **options
        The method's own options (see ``get_method(method).options``).

    Returns
    -------
    FitResult
        ``params``, ``max_relative_error`` on the epicenter and where it is reached
        (``argmax_t``, ``argmax_theta``), ``max_absolute_error`` and ``monotonic`` over
        all of [0, 1].

    Raises
    ------
    ValueError
        For an unknown method or option, an invalid option value, an ``n`` or
        ``epicenter`` outside its range, or a bound the method cannot meet at ``n`` (the
        message names the smallest it meets).

    Examples
    --------
    >>> result = fit("scaled-schlick", 64)
    >>> 1.0 < result.params["a"] / 64 < 1.3, result.max_relative_error < 0.03
    (True, True)
    >>> round(255 * result.max_absolute_error, 1)  # in 8-bit steps, far off the epicenter
    40.8
    """
    record = get_method(method)
    value = validate_exponent(n)
    epicenter = validate_epicenter(epicenter)
    if "epicenter" in record.options:
        options = {**options, "epicenter": epicenter}
    bound = check_bound_option(max_absolute_error)
    bounded = "max_absolute_error" in record.options
    if bounded:
        options = {**options, "max_absolute_error": bound}
    prepared = prepare(record.name, value, **options)
    least = prepared.params.get("least_bound")
    if least is not None:
        raise ValueError(
            f"{record.name} with options {_shown(options)} cannot hold |f - t^n| <= "
            f"{255 * bound:.4g}/255 on [0, 1] at n = {value:g} under the relative "
            f"criterion: the smallest bound it meets is {255 * least:.4g}/255 "
            f"(max_absolute_error = {least * (1 + BOUND_RTOL):.6g})"
        )
    extrema = error_extrema(prepared, value, epicenter)
    return FitResult(
        method=record.name,
        n=value,
        epicenter=epicenter,
        params=thawed_value(prepared.params),  # the caller's own copy of the cached values
        max_relative_error=extrema.max_relative_error,
        argmax_t=extrema.argmax_t,
        argmax_theta=theta_of(extrema.argmax_t),
        overshoot=extrema.overshoot,
        undershoot=extrema.undershoot,
        max_absolute_error=measured_absolute_error(prepared, value),
        monotonic=is_monotonic(prepared, value),
        options={k: v for k, v in options.items() if k not in ("epicenter", "max_absolute_error")},
        bound=prepared.params.get("max_absolute_error") if bounded else None,
        max_display_error=max_display_error(prepared, value),
    )


def _shown(options: dict) -> str:
    shown = {k: v for k, v in options.items() if k not in ("epicenter", "max_absolute_error")}
    return ", ".join(f"{k}={v}" for k, v in shown.items()) or "(defaults)"
