"""Which OpenGL platform MuJoCo renders with: chosen once, before MuJoCo is first imported.

MuJoCo reads ``MUJOCO_GL`` when it is imported. Unset, it uses GLFW, which needs a display;
on a headless machine every render then fails with "an OpenGL platform library has not been
loaded". The ``pam`` entry point (and so every service's ``__main__``, which goes through it)
calls ``choose_platform`` first: with no ``MUJOCO_GL`` and no display it picks EGL, or OSMesa
when EGL's library is missing. A ``MUJOCO_GL`` that is set is always left as it is.
"""

from __future__ import annotations

import ctypes
import os
import sys
from collections.abc import MutableMapping

# MUJOCO_GL value -> the shared libraries that provide it, in order of preference.
_HEADLESS = (
    ("egl", ("libEGL.so.1", "libEGL.so")),
    ("osmesa", ("libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so")),
)


def _loadable(library: str) -> bool:
    try:
        ctypes.CDLL(library)
    except OSError:
        return False
    return True


def choose_platform(environ: MutableMapping[str, str] | None = None) -> str | None:
    """Set ``MUJOCO_GL`` for a headless Linux machine and return it (or the value already
    set); None where GLFW is the right choice (a display, or not Linux) or nothing is found.

    Must run before ``import mujoco`` anywhere in the process; it has no effect after.
    """
    env = os.environ if environ is None else environ
    if env.get("MUJOCO_GL"):
        return env["MUJOCO_GL"]
    if not sys.platform.startswith("linux") or env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"):
        return None
    wanted = env.get("PYOPENGL_PLATFORM", "").lower()  # MuJoCo refuses a platform that differs
    for name, libraries in _HEADLESS:
        if wanted and wanted != name:
            continue
        if any(_loadable(lib) for lib in libraries):
            env["MUJOCO_GL"] = name
            return name
    return None


HELP = (
    "Renders headless by itself: with MUJOCO_GL unset and no display, it uses EGL "
    "(OSMesa if EGL is missing)."
)
