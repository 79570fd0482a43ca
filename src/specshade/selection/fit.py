"""One method, by name, fitted for one exponent and measured on the epicenter: :func:`fit`.

It needs the method registry, so it sits above :mod:`specshade.lobes`; the fitter itself,
:mod:`specshade.fitting`, sits below the registry.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from .._validation import validate_epicenter, validate_exponent
from ..defaults import EPICENTER
from ..fitting.minimax import error_extrema, is_monotonic, max_absolute_error, theta_of
from ..forms.base import thawed_value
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
        :func:`specshade.specular` returns it (0.5/255 is 8-bit lossless).
    monotonic : bool
        Whether the lobe never rises as $t$ falls, checked on a dense grid of [0, 1].
    options : dict
        The options the method was prepared with (``epicenter`` left out).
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

    def to_dict(self) -> dict:
        return asdict(self)


def fit(method: str, n, epicenter: float = EPICENTER, **options) -> FitResult:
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
        For an unknown method or option, an invalid option value, or an ``n`` or
        ``epicenter`` outside its range.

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
    prepared = prepare(record.name, value, **options)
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
        max_absolute_error=max_absolute_error(prepared, value),
        monotonic=is_monotonic(prepared, value),
        options={k: v for k, v in options.items() if k != "epicenter"},
    )
