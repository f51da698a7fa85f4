"""Headless rendering of the policy's camera views (needs ``MUJOCO_GL=egl`` without a display).

A LeRobot policy reads three views, as in the paper: the two back cameras (``left_back``,
``right_back``) and the wrist camera (``fr3/wrist_cam``). Frames are small (96 x 128 by
default) so recording and CPU inference stay cheap.
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Sequence

import mujoco
import numpy as np

# Policy feature key suffix -> MuJoCo camera name, for the scenes this package builds.
DEFAULT_VIEWS: dict[str, str] = {
    "left_back": "left_back",
    "right_back": "right_back",
    "wrist": "fr3/wrist_cam",
}


def _release(renderer: mujoco.Renderer) -> None:
    """Make no GL context current on this thread (EGL only), so another thread may use or
    free the renderer later; MuJoCo leaves its context current after each call."""
    context = getattr(renderer, "_gl_context", None)
    egl = sys.modules.get("mujoco.egl")  # loaded by MuJoCo when MUJOCO_GL=egl
    if context is None or egl is None or not isinstance(context, egl.GLContext):
        return
    from OpenGL import EGL

    if egl.EGL_DISPLAY is not None:
        EGL.eglMakeCurrent(
            egl.EGL_DISPLAY, EGL.EGL_NO_SURFACE, EGL.EGL_NO_SURFACE, EGL.EGL_NO_CONTEXT
        )


class CameraRig:
    """Renders named cameras of ``model``/``data`` to (H, W, 3) uint8 RGB.

    One renderer, made on first use, shared by every thread: calls are serialised and the
    GL context is released after each, because an EGL context may be current on one thread
    only (the executor renders on its worker thread, a recorder or a test on its own).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        views: dict[str, str] | None = None,
        height: int = 96,
        width: int = 128,
    ) -> None:
        self.model, self.data = model, data
        self.views = dict(DEFAULT_VIEWS if views is None else views)
        self.height, self.width = height, width
        for key, cam in self.views.items():
            if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, cam) < 0:
                raise ValueError(f"view {key!r}: the scene has no camera {cam!r}")
        self._lock = threading.Lock()
        self._renderer: mujoco.Renderer | None = None

    def render(self, keys: Sequence[str] | None = None) -> dict[str, np.ndarray]:
        """View key -> a fresh (H, W, 3) uint8 image of the current state (all views by default)."""
        out: dict[str, np.ndarray] = {}
        with self._lock:
            if self._renderer is None:
                self._renderer = mujoco.Renderer(self.model, self.height, self.width)
                # Software EGL (no GPU) spends ~95% of a frame on shadows: 150 -> 5 ms a view.
                for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
                    self._renderer.scene.flags[flag] = False
            try:
                for key in self.views if keys is None else keys:
                    if key not in self.views:
                        raise KeyError(f"no view {key!r}; views: {sorted(self.views)}")
                    self._renderer.update_scene(self.data, camera=self.views[key])
                    out[key] = self._renderer.render().copy()
            finally:
                _release(self._renderer)
        return out

    def close(self) -> None:
        """Free the renderer (from any thread)."""
        with self._lock:
            if self._renderer is not None:
                self._renderer.close()
                _release(self._renderer)
                self._renderer = None
