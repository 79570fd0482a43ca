r"""The Blinn/Phong material of a surface, and materials read from mesh files.

A mesh file's own material becomes a :class:`Material`: an OBJ's MTL ``Kd``, ``Ks`` and
``Ns`` directly; a glTF PBR material's base colour as the diffuse reflectance and its
roughness $r$ as $n = 2/\alpha^2 - 2$ with $\alpha = r^2$, clamped to [1, 1024].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import N_MAX, N_MIN, validate_exponent
from .camera import as_vector


def color_vector(value, what: str) -> tuple:
    vector = as_vector(value, what)
    if np.any(vector < 0.0):
        raise ValueError(f"{what} must not be negative, got {value!r}")
    return tuple(float(v) for v in vector)


def non_negative(value, what: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{what} = {value!r} must be a number") from None
    if not (math.isfinite(number) and number >= 0.0):
        raise ValueError(f"{what} = {value!r} must be finite and not negative")
    return number


@dataclass(frozen=True)
class Material:
    """A Blinn/Phong material.

    Parameters
    ----------
    diffuse
        Linear RGB diffuse reflectance (Lambertian part), each in [0, 1] for a physical one.
    specular
        Linear RGB colour of the highlight.
    k_s
        Weight of the specular term; the highlight's peak colour is ``k_s * specular``.
    exponent
        The lobe's exponent n in [1, 1024], or ``None`` to take the renderer's ``n``.
    name
        For listings.
    """

    diffuse: tuple = (0.55, 0.35, 0.25)
    specular: tuple = (1.0, 1.0, 1.0)
    k_s: float = 0.5
    exponent: float | None = None
    name: str = "default"

    def __post_init__(self):
        object.__setattr__(self, "diffuse", color_vector(self.diffuse, "diffuse color"))
        object.__setattr__(self, "specular", color_vector(self.specular, "specular color"))
        object.__setattr__(self, "k_s", non_negative(self.k_s, "k_s"))
        if self.exponent is not None:
            object.__setattr__(self, "exponent", validate_exponent(self.exponent))


def _clamp_exponent(value: float) -> float:
    return float(min(max(value, N_MIN), N_MAX))


def material_from_trimesh(geometry) -> Material:
    """The :class:`Material` of a trimesh geometry: its MTL values where the file had them."""
    defaults = Material()
    visual = getattr(geometry, "visual", None)
    source = getattr(visual, "material", None)
    if source is None:
        return defaults
    kwargs = getattr(source, "kwargs", None) or {}
    name = str(getattr(source, "name", None) or defaults.name)
    if "kd" in kwargs or "ks" in kwargs or "ns" in kwargs:  # an OBJ's MTL
        diffuse = _rgb(kwargs.get("kd"), defaults.diffuse)
        specular = _rgb(kwargs.get("ks"), None)
        exponent = kwargs.get("ns")
        return Material(
            diffuse=diffuse,
            specular=specular if specular is not None else defaults.specular,
            k_s=1.0 if specular is not None else defaults.k_s,
            exponent=_clamp_exponent(float(exponent))
            if exponent is not None and _is_number(exponent)
            else None,
            name=name,
        )
    base = getattr(source, "baseColorFactor", None)
    roughness = getattr(source, "roughnessFactor", None)
    if base is not None or roughness is not None:  # a glTF PBR material
        diffuse = defaults.diffuse
        if base is not None:
            base = np.asarray(base, dtype=np.float64).reshape(-1)[:3]
            diffuse = tuple(base / 255.0 if base.max() > 1.0 else base)
        exponent = None
        if roughness is not None and _is_number(roughness):
            alpha = max(float(roughness), 1e-3) ** 2
            exponent = _clamp_exponent(2.0 / alpha**2 - 2.0)
        return Material(diffuse=diffuse, exponent=exponent, name=name)
    return defaults


def _is_number(value) -> bool:
    try:
        return math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


def _rgb(value, fallback):
    if value is None:
        return fallback
    values = np.asarray(value, dtype=np.float64).reshape(-1)
    if values.size == 1:
        values = np.repeat(values, 3)
    if values.size < 3 or not np.all(np.isfinite(values[:3])):
        return fallback
    return tuple(float(v) for v in np.clip(values[:3], 0.0, None))
