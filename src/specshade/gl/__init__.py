"""OpenGL, headless (EGL, no display): contexts, and the exported GLSL run by a real driver.

* :func:`evaluate_lobe` runs an exported lobe on an array of cosines (and
  :func:`evaluate_lobe_vectors` the cross-product variant on vectors):
  :mod:`~specshade.gl.evaluate`.
* :func:`gl_available` says whether OpenGL works here and, if not, what is missing;
  :class:`GLUnavailableError` (a ``RuntimeError``) is raised with that message otherwise
  (:mod:`~specshade.gl.context`).

The renderer's OpenGL backend is :mod:`specshade.render.gl_renderer`, above this package
(``render(..., backend="gl")``). Nothing here imports ``moderngl`` until a context is
needed, so the package imports everywhere.
"""

from __future__ import annotations

from .context import (
    GLUnavailableError,
    current_gl_context,
    gl_available,
    gl_context,
    gl_renderer,
)
from .evaluate import evaluate_expression, evaluate_lobe, evaluate_lobe_vectors

__all__ = [
    "GLUnavailableError",
    "current_gl_context",
    "evaluate_expression",
    "evaluate_lobe",
    "evaluate_lobe_vectors",
    "gl_available",
    "gl_context",
    "gl_renderer",
]
