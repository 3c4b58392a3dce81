"""Headless rendering: MuJoCo's OpenGL backend, pygame's drivers, cheap MuJoCo frames.

MuJoCo renders offscreen through EGL or OSMesa. Both gymnasium's MuJoCo renderer and
dm_control read ``MUJOCO_GL`` (dm_control when it is first imported, PyOpenGL picks its
platform on its first import too), so :func:`choose_mujoco_gl` must run before either renders
or is imported. Classic-control environments draw with pygame, which needs no display once
SDL's video driver is "dummy", and must be kept from taking over SIGTERM.
"""

from __future__ import annotations

import ctypes.util
import os
from typing import Any

# MUJOCO_GL value -> the shared library it loads; tried in this order.
_MUJOCO_GL_LIBRARIES: tuple[tuple[str, str], ...] = (("egl", "EGL"), ("osmesa", "OSMesa"))


class RenderingUnavailableError(RuntimeError):
    """No headless OpenGL library for MuJoCo was found."""


def keep_signals_from_sdl() -> None:
    """Keeps pygame's SDL from installing its own signal handlers (unless the user set it).

    By default SDL's video init (``pygame.display.init()``, which gymnasium calls on the first
    ``render()``) takes over SIGTERM and SIGINT where their handler is still the default, and
    turns them into SDL quit events, which nobody reads in a headless env. Python handles
    SIGINT itself, so it is SIGTERM that a process lost once it had rendered one frame: it could
    no longer be stopped by ``timeout``, Slurm, a grid stopping a run or PR_SET_PDEATHSIG,
    only by SIGKILL. Must run before that call.
    """
    os.environ.setdefault("SDL_NO_SIGNAL_HANDLERS", "1")


def use_headless_pygame() -> None:
    """Lets pygame draw without a display or sound card (unless the user chose drivers).

    Also :func:`keep_signals_from_sdl`.
    """
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
    keep_signals_from_sdl()


def choose_mujoco_gl() -> str | None:
    """Sets ``MUJOCO_GL`` (and ``PYOPENGL_PLATFORM``) to EGL or OSMesa if it is unset.

    A value the user set is kept as it is.

    Returns:
        The backend in use, or None when neither library is installed.
    """
    chosen = os.environ.get("MUJOCO_GL")
    if chosen:
        return chosen
    for backend, library in _MUJOCO_GL_LIBRARIES:
        if ctypes.util.find_library(library):
            os.environ["MUJOCO_GL"] = backend
            os.environ.setdefault("PYOPENGL_PLATFORM", backend)
            return backend
    return None


def require_mujoco_gl(what: str) -> str:
    """Like :func:`choose_mujoco_gl`, for an environment that will render.

    Args:
        what: The environment, for the error message.

    Returns:
        The backend in use.

    Raises:
        RenderingUnavailableError: Neither EGL nor OSMesa is installed and MUJOCO_GL is unset.
    """
    backend = choose_mujoco_gl()
    if backend is None:
        raise RenderingUnavailableError(
            f"{what} renders with MuJoCo, which needs a headless OpenGL library: install EGL "
            "(Debian: libegl1) or OSMesa (Debian: libosmesa6), or set MUJOCO_GL"
        )
    return backend


def disable_shadows_and_reflections(model: Any) -> None:
    """Turns off MuJoCo's shadows and reflections, which dominate the cost of small frames.

    Must run before the first frame: the shadow map is sized when the render context is made.

    Args:
        model: A ``mujoco.MjModel`` or dm_control's wrapper of one.
    """
    model.vis.quality.shadowsize = 0
    model.mat_reflectance[:] = 0.0
