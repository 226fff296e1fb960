"""Depth and segmentation of one camera from a single render pass (public MuJoCo API only).

mujoco.Renderer renders twice for depth and segmentation; the same pass in segmentation mode
already fills the depth buffer, so reading both buffers after one `mjr_render` halves the cost of
the depth sensor. Depth is linearised from MuJoCo's reversed-Z buffer to metric z along the
optical axis, as mujoco.Renderer does.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator

import mujoco
import numpy as np


class DepthSegRenderer:
    def __init__(self, model: mujoco.MjModel, camera: str, width: int, height: int) -> None:
        self.model = model
        self.width, self.height = width, height
        self._gl = mujoco.GLContext(width, height)
        self._closed = False
        with self._current():
            self._scene = mujoco.MjvScene(model, maxgeom=10_000)
            self._con = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
            self._con.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR  # reversed Z: precise
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._cam.fixedcamid = model.camera(camera).id
        self._opt = mujoco.MjvOption()
        self._pert = mujoco.MjvPerturb()
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._rgb = np.empty((height, width, 3), np.uint8)
        self._depth = np.empty((height, width), np.float32)

    @contextlib.contextmanager
    def _current(self) -> Iterator[None]:
        """The GL context current for this block only, then released: an EGL context left
        current in one thread cannot be made current in another (EGL_BAD_ACCESS), and a
        SimRig may be closed from another thread than the one that rendered (in-process
        users; the device server closes it in its sim thread)."""
        as_current = getattr(self._gl, "as_current", None)  # EGL's; OSMesa/GLFW have none
        if as_current is None:
            self._gl.make_current()
            yield
            return
        with as_current():
            yield

    def render(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """(z [m] float32 (H, W), segmentation int32 (H, W, 2): object id, mjtObj; -1 = none)."""
        with self._current():
            return self._render(data)

    def _render(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        mujoco.mjv_updateScene(self.model, data, self._opt, self._pert, self._cam,
                               mujoco.mjtCatBit.mjCAT_ALL, self._scene)
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
        self._scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
        mujoco.mjr_render(self._rect, self._scene, self._con)
        mujoco.mjr_readPixels(self._rgb, self._depth, self._rect, self._con)
        extent = self.model.stat.extent
        znear = np.float32(self.model.vis.map.znear * extent)
        zfar = np.float32(self.model.vis.map.zfar * extent)
        c = -(zfar + znear) / (zfar - znear)
        d = -(np.float32(2) * zfar * znear) / (zfar - znear)
        c, d = np.float32(-0.5) * c - np.float32(0.5), np.float32(-0.5) * d  # reversed Z
        z = (d / (self._depth.astype(np.float64) + c)).astype(np.float32)[::-1]
        ids = self._rgb.astype(np.int32)
        segimage = (ids[:, :, 0] + (ids[:, :, 1] << 8) + (ids[:, :, 2] << 16))[::-1]
        n = self._scene.ngeom
        table = np.full((n + 1, 2), -1, np.int32)
        for g in self._scene.geoms[:n]:
            if g.segid != -1:
                table[g.segid + 1] = (g.objid, g.objtype)
        return np.ascontiguousarray(z), table[segimage]

    def close(self) -> None:
        """Free the MjrContext in this renderer's own GL context, then the context; a second
        call does nothing. The device server calls it from the sim thread, the one that
        rendered (devices/server/process.py); any thread works while no other one has the
        context current, which `_current` ensures after every render."""
        if self._closed:
            return
        self._closed = True
        with self._current():
            self._con.free()
        self._gl.free()


def release_current_context() -> None:
    """Release whatever GL context this thread has current (EGL only: OSMesa and GLFW
    contexts are not bound to a thread this way). mujoco.Renderer leaves its context current
    after rendering, and a context still current in one thread cannot be made current in
    another (EGL_BAD_ACCESS) to be freed there."""
    if os.environ.get("MUJOCO_GL", "").lower() != "egl":
        return
    from OpenGL import EGL  # noqa: PLC0415 (only with EGL, which mujoco.egl imports anyway)

    display = EGL.eglGetCurrentDisplay()
    if display and EGL.eglGetCurrentContext():
        EGL.eglMakeCurrent(display, EGL.EGL_NO_SURFACE, EGL.EGL_NO_SURFACE, EGL.EGL_NO_CONTEXT)
