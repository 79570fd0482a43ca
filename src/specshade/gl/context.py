"""A headless OpenGL context: EGL through moderngl, no display and no X server.

:func:`gl_context` creates one standalone context per process (OpenGL 3.3 core or later)
and keeps it; :func:`gl_available` says whether that works here and, if not, which piece is
missing. On Debian and Ubuntu the system pieces are the packages ``libegl1`` (the EGL
loader), ``libgl1`` (the GL loader), ``libegl-mesa0`` (Mesa's EGL) and ``libgl1-mesa-dri``
(Mesa's drivers, llvmpipe among them, which renders on the CPU where there is no GPU); the
Python piece is ``moderngl``.
"""

from __future__ import annotations

import ctypes
import glob
import threading
from collections import OrderedDict
from contextlib import contextmanager

__all__ = [
    "GLUnavailableError",
    "ProgramCache",
    "MIN_GL_VERSION",
    "gl_available",
    "gl_context",
    "gl_renderer",
    "current_gl_context",
    "release_later",
]

MIN_GL_VERSION = 330
_LOCK = threading.RLock()
_STATE: dict = {"context": None, "error": None}
# GL objects whose owners were collected, released on the next entry into current_gl_context
# (a finalizer may run on any thread, where the context is not current).
_PENDING_RELEASE: list = []

# (shared library, Debian/Ubuntu package that provides it)
_SYSTEM_LIBRARIES = (("libEGL.so.1", "libegl1"), ("libGL.so.1", "libgl1"))
_MESA_EGL = ("libEGL_mesa.so.0", "libegl-mesa0")
_MESA_DRIVER_PATTERNS = (
    "/usr/lib/*/dri/swrast_dri.so",
    "/usr/lib/dri/swrast_dri.so",
    "/usr/lib64/dri/swrast_dri.so",
    "/usr/lib/*/libgallium*.so",
)


class GLUnavailableError(RuntimeError):
    """OpenGL cannot be used here; the message names the missing piece."""


def _can_load(library: str) -> bool:
    try:
        ctypes.CDLL(library)
    except OSError:
        return False
    return True


def _diagnose(error: BaseException) -> str:
    """Why context creation failed, in terms of what to install."""
    missing = [
        f"{library} (install the system package {package})"
        for library, package in _SYSTEM_LIBRARIES
        if not _can_load(library)
    ]
    if missing:
        return "OpenGL is unavailable: missing " + "; ".join(missing)
    hints = []
    if not _can_load(_MESA_EGL[0]):
        hints.append(f"{_MESA_EGL[0]} (system package {_MESA_EGL[1]})")
    if not any(glob.glob(pattern) for pattern in _MESA_DRIVER_PATTERNS):
        hints.append("Mesa's drivers, swrast_dri.so (system package libgl1-mesa-dri)")
    detail = f"{type(error).__name__}: {error}"
    if hints:
        return (
            f"OpenGL is unavailable: no EGL context could be created ({detail}); "
            f"missing {'; '.join(hints)}"
        )
    return f"OpenGL is unavailable: no EGL context could be created ({detail})"


def _create():
    try:
        import moderngl
    except ImportError as error:
        raise GLUnavailableError(
            f"OpenGL is unavailable: the Python package moderngl is not installed ({error}); "
            "pip install moderngl"
        ) from None
    try:
        context = moderngl.create_standalone_context(backend="egl")
    except Exception as error:  # glcontext raises plain Exceptions for a missing library
        raise GLUnavailableError(_diagnose(error)) from None
    if context.version_code < MIN_GL_VERSION:
        version = context.version_code
        context.release()
        offered = f"{version // 100}.{version % 100 // 10}"
        needed = f"{MIN_GL_VERSION // 100}.{MIN_GL_VERSION % 100 // 10}"
        raise GLUnavailableError(
            f"OpenGL is unavailable: the context offers OpenGL {offered}, specshade needs "
            f"{needed} core or later"
        )
    # Creation leaves the context current on this thread, and an EGL context can be current
    # on one thread only: release it, so that current_gl_context can make it current anywhere.
    context.__enter__()
    context.__exit__(None, None, None)
    return context


def gl_context():
    """The process's standalone context, created on first use (not current on any thread:
    use it inside :func:`current_gl_context`).

    Returns
    -------
    moderngl.Context
        The one standalone context of the process, the same object on every call.

    Raises
    ------
    GLUnavailableError
        Naming what is missing (moderngl, a system library, Mesa's drivers) or what the
        driver said. The failure is remembered: later calls raise at once.
    """
    with _LOCK:
        if _STATE["context"] is not None:
            return _STATE["context"]
        if _STATE["error"] is not None:
            raise GLUnavailableError(_STATE["error"])
        try:
            _STATE["context"] = _create()
        except GLUnavailableError as error:
            _STATE["error"] = str(error)
            raise
        return _STATE["context"]


@contextmanager
def current_gl_context():
    """The context, current on the calling thread, for the duration of a ``with`` block.

    One thread at a time holds it (a process-wide re-entrant lock); every GL call of
    specshade runs inside such a block, so the backend can be used from any thread.

    Yields
    ------
    moderngl.Context
        The context of :func:`gl_context`, current until the block ends; GL objects passed
        to :func:`release_later` are released on entry.

    Raises
    ------
    GLUnavailableError
        As :func:`gl_context`.
    """
    context = gl_context()
    with _LOCK:
        with context:
            while _PENDING_RELEASE:
                try:
                    _PENDING_RELEASE.pop().release()
                except Exception:  # already released with its context
                    pass
            yield context


def release_later(gl_object) -> None:
    """Release ``gl_object`` on the next entry into :func:`current_gl_context` (safe from
    any thread, e.g. a finalizer)."""
    _PENDING_RELEASE.append(gl_object)


class ProgramCache:
    """Compiled programs by source, the ``capacity`` most recently used kept (a sweep over
    exponents compiles one program per exponent; older ones are released). Use inside a
    :func:`current_gl_context`."""

    def __init__(self, capacity: int = 64):
        self.capacity = int(capacity)
        self._programs: OrderedDict = OrderedDict()

    def get(self, context, key, vertex_shader: str, fragment_shader: str):
        program = self._programs.get(key)
        if program is not None:
            self._programs.move_to_end(key)
            return program
        program = context.program(vertex_shader=vertex_shader, fragment_shader=fragment_shader)
        self._programs[key] = program
        while len(self._programs) > self.capacity:
            _, oldest = self._programs.popitem(last=False)
            oldest.release()
        return program


def gl_available() -> tuple[bool, str]:
    """``(True, renderer)`` where a context can be created, else ``(False, reason)``.

    Returns
    -------
    tuple of (bool, str)
        Whether OpenGL is usable here, and the renderer and OpenGL version, or why not.

    Examples
    --------
    >>> ok, reason = gl_available()
    >>> isinstance(ok, bool) and isinstance(reason, str)
    True
    """
    try:
        with current_gl_context() as context:
            return True, f"{context.info['GL_RENDERER']} (OpenGL {context.info['GL_VERSION']})"
    except GLUnavailableError as error:
        return False, str(error)


def gl_renderer() -> str:
    """The driver's name for the renderer (``GL_RENDERER``), e.g. ``llvmpipe (LLVM 15...)``.

    Returns
    -------
    str
        The ``GL_RENDERER`` string.

    Raises
    ------
    GLUnavailableError
        Where no OpenGL context can be created.
    """
    with current_gl_context() as context:
        return str(context.info["GL_RENDERER"])
