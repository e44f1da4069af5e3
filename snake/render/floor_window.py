"""The ground plane's grid drawn only under the camera: the same floor at a quarter less CPU per frame.

MuJoCo's classic renderer draws an infinite plane as one display list of mjMAXPLANEGRID x mjMAXPLANEGRID =
40000 quads, 2.1 zfar across (``makePlane`` in MuJoCo's render_context.c), and mjv_updateScene moves it under the
camera in steps of the texture's period. On llvmpipe every one of its 160000 vertices is transformed, lit and
clipped in every frame: ~4-6 ms of a 640x480 frame of the snake's side camera, which sees a few hundred of the
cells (docs/video.md, "Where a frame's time goes").

:class:`FloorWindow` compiles, in the renderer's GL context, a display list of only the cells the camera's ground
footprint touches, with the vertices, normal and texture coordinates MuJoCo's list has for those cells
(:func:`plane_grid`), and points the scene's floor geom at it (its ``dataid``) in each frame whose footprint it
covers. The cells left out lie outside the view frustum, so they draw no pixel. Where the footprint is unbounded
(a ray of the frustum misses the ground nearer than the far plane: the sky can show) MuJoCo's own list is drawn.
The frames are the same pixel for pixel as with MuJoCo's list (``tests/test_floor_window.py``, over whole fig9
videos of every camera).
"""

from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["FloorWindow", "plane_grid", "ground_footprint", "flat_ground_geom"]

PAD_CELLS = 2
"""Cells added on every side when a window is (re)built, so that the footprint's small moves from frame to frame
(the snake's centre of mass, which the cameras follow) reuse the list instead of rebuilding it."""

FOOTPRINT_MARGIN = 0.05
"""The frustum of :func:`ground_footprint` is widened by this fraction on every side (MuJoCo's own rounding of
the frustum and its aspect-ratio rule), as in snake.render.video.sky_visible."""


def flat_ground_geom(model: mujoco.MjModel) -> int | None:
    """The geom id of an infinite ground plane z = 0 facing up (a plane geom of the world body at the origin,
    unrotated, of size 0 in x and y), or None."""
    for g in np.flatnonzero((model.geom_bodyid == 0) & (model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE)):
        if (np.all(model.geom_size[g, :2] == 0) and np.all(model.geom_pos[g] == 0)
                and np.allclose(model.geom_quat[g], (1, 0, 0, 0), rtol=0, atol=1e-12)):
            return int(g)
    return None


def plane_grid(model: mujoco.MjModel, geom: int) -> tuple[np.ndarray, np.ndarray]:
    """The grid lines (mjMAXPLANEGRID + 1,) m along the plane's x and y of the display list MuJoCo's classic
    renderer makes for the infinite plane ``geom``, in the plane's frame: cells of d = (2.1 zfar + 2 sX) / N
    centred on 0, sX = 2 / texrepeat (computed in single precision, as MuJoCo's float texrepeat makes it) or
    2.1 zfar / (N - 2) without a texture repeat, zfar = vis.map.zfar x stat.extent, N = mjMAXPLANEGRID."""
    n = mujoco.mjMAXPLANEGRID
    zfar = float(model.vis.map.zfar) * float(model.stat.extent)
    matid = int(model.geom_matid[geom])
    lines = []
    for k in range(2):
        repeat = np.float32(model.mat_texrepeat[matid, k]) if matid >= 0 else np.float32(0)
        step = float(np.float32(2) / repeat) if repeat > 0 else 2.1 * zfar / (n - 2)
        d = (2.1 * zfar + 2 * step) / n
        lines.append(d * np.arange(n + 1, dtype=np.float64) - d * (n // 2))
    return lines[0], lines[1]


def ground_footprint(camera: mujoco.MjvGLCamera, aspect: float, margin: float = FOOTPRINT_MARGIN) -> np.ndarray | None:
    """(4, 2) m: where the four corner rays of ``camera``'s view frustum (widened by ``margin`` on every side;
    aspect = width / height) meet the ground z = 0, or None when one does not meet it nearer than the far
    plane (the visible ground is then unbounded) or the camera is orthographic or not above the ground.

    A ray through the near-plane point (x, y) has the direction forward + (x right + y up) / near per unit of
    depth; the ground the image shows is the quadrilateral of the four corner points (a plane's image is a
    projective map of it)."""
    if camera.orthographic:
        return None
    pos = np.asarray(camera.pos, dtype=float)
    forward = np.asarray(camera.forward, dtype=float)
    up = np.asarray(camera.up, dtype=float)
    right = np.cross(forward, up)
    near, far = float(camera.frustum_near), float(camera.frustum_far)
    if not (pos[2] > 0 and near > 0 and far > near):
        return None
    half_h = 0.5 * (camera.frustum_top - camera.frustum_bottom) * (1 + margin)
    mid_h = 0.5 * (camera.frustum_top + camera.frustum_bottom)
    half_w = max(float(camera.frustum_width), half_h * aspect) * (1 + margin)
    corners = []
    for x in (camera.frustum_center - half_w, camera.frustum_center + half_w):
        for y in (mid_h - half_h, mid_h + half_h):
            ray = forward + (x * right + y * up) / near
            if not ray[2] < -pos[2] / far:  # looks up, or meets the ground beyond the far plane
                return None
            corners.append((pos - pos[2] / ray[2] * ray)[:2])
    return np.array(corners)


class FloorWindow:
    """A display list of the cells of an infinite ground plane's grid under the camera (module docstring).

    Made once per renderer, after its GL context and MjrContext exist (``mujoco.Renderer``); :meth:`apply` once
    per frame, after ``update_scene`` and before ``render``. Only for an unrotated plane at the origin
    (:func:`flat_ground_geom`) drawn without shadows and reflections (a shadow or reflection pass could show
    cells outside the camera's footprint)."""

    def __init__(self, renderer: mujoco.Renderer, model: mujoco.MjModel, geom: int) -> None:
        # GL calls go to the current context: the renderer's, which mujoco.Renderer makes current when made and
        # before each render (one renderer per process here). OpenGL is imported only now, once mujoco has
        # chosen the GL platform (PYOPENGL_PLATFORM) for MUJOCO_GL.
        from OpenGL import GL

        self._gl = GL
        self._renderer = renderer
        self.geom = geom
        self.grid_x, self.grid_y = plane_grid(model, geom)
        self._base = int(renderer._mjr_context.basePlane)  # noqa: SLF001 (mujoco.Renderer keeps its MjrContext there)
        self._list = 0
        self._window = (0, 0, 0, 0)  # cells [i0, i1) x [j0, j1) of the current list
        self.rebuilds = 0  # lists compiled so far
        self._usable = True  # False after a list could not be made: MuJoCo's own list from then on

    @classmethod
    def make(cls, renderer: mujoco.Renderer, model: mujoco.MjModel, geom: int) -> FloorWindow | None:
        """A FloorWindow, or None where one cannot be made here (PyOpenGL missing, or a mujoco.Renderer without
        the attributes it uses): the frames are then drawn from MuJoCo's own list, as before."""
        try:
            return cls(renderer, model, geom)
        except (ImportError, AttributeError):
            return None

    def _cells(self, local_xy: np.ndarray) -> tuple[int, int, int, int]:
        n = len(self.grid_x) - 1
        lo, hi = local_xy.min(axis=0), local_xy.max(axis=0)
        i0 = int(np.searchsorted(self.grid_x, lo[0], side="right")) - 1
        i1 = int(np.searchsorted(self.grid_x, hi[0], side="left")) + 1
        j0 = int(np.searchsorted(self.grid_y, lo[1], side="right")) - 1
        j1 = int(np.searchsorted(self.grid_y, hi[1], side="left")) + 1
        return max(i0, 0), min(i1, n), max(j0, 0), min(j1, n)

    def _compile(self, window: tuple[int, int, int, int]) -> bool:
        """Compile the list of cells ``window`` as MuJoCo's makePlane does (GL_QUADS, normal +z, the texture
        coordinates of an infinite plane: u = x / 2, v = -y / 2). False when the list's id cannot be reached
        through a geom's dataid (an id below MuJoCo's plane lists)."""
        gl = self._gl
        i0, i1, j0, j1 = window
        new = int(gl.glGenLists(1))
        if new <= self._base:
            gl.glDeleteLists(new, 1)
            return False
        gx, gy = self.grid_x, self.grid_y
        gl.glNewList(new, gl.GL_COMPILE)
        try:
            gl.glBegin(gl.GL_QUADS)
            gl.glNormal3d(0.0, 0.0, 1.0)
            for x in range(i0, i1):
                x0, x1 = float(gx[x]), float(gx[x + 1])
                for y in range(j0, j1):
                    y0, y1 = float(gy[y]), float(gy[y + 1])
                    gl.glTexCoord2d(0.5 * x0, -0.5 * y0)
                    gl.glVertex3d(x0, y0, 0.0)
                    gl.glTexCoord2d(0.5 * x1, -0.5 * y0)
                    gl.glVertex3d(x1, y0, 0.0)
                    gl.glTexCoord2d(0.5 * x1, -0.5 * y1)
                    gl.glVertex3d(x1, y1, 0.0)
                    gl.glTexCoord2d(0.5 * x0, -0.5 * y1)
                    gl.glVertex3d(x0, y1, 0.0)
            gl.glEnd()
        finally:  # never leave the context compiling: MuJoCo's drawing would go into the list
            gl.glEndList()
        if self._list:
            gl.glDeleteLists(self._list, 1)
        self._list, self._window = new, window
        self.rebuilds += 1
        return True

    def apply(self, scene: mujoco.MjvScene, aspect: float) -> bool:
        """Point the scene's floor geom at a list of the cells under the camera (compiling one when the current
        list does not cover them). Returns whether it did; False leaves MuJoCo's own list (unbounded footprint,
        or the floor not in the scene)."""
        if not self._usable:
            return False
        floor = next((g for g in scene.geoms[:scene.ngeom]
                      if g.type == mujoco.mjtGeom.mjGEOM_PLANE and g.objtype == mujoco.mjtObj.mjOBJ_GEOM
                      and g.objid == self.geom), None)
        corners = [ground_footprint(scene.camera[c], aspect) for c in range(2)]
        if floor is None or any(c is None for c in corners):
            return False
        local = np.concatenate(corners) - np.asarray(floor.pos[:2], dtype=float)
        need = self._cells(local)
        i0, i1, j0, j1 = self._window
        if not (i0 <= need[0] and need[1] <= i1 and j0 <= need[2] and need[3] <= j1):
            n = len(self.grid_x) - 1
            wide = (max(need[0] - PAD_CELLS, 0), min(need[1] + PAD_CELLS, n),
                    max(need[2] - PAD_CELLS, 0), min(need[3] + PAD_CELLS, n))
            try:
                self._renderer._gl_context.make_current()  # noqa: SLF001 (the renderer's own context)
                made = self._compile(wide)
            except Exception:  # noqa: BLE001 (a GL error of PyOpenGL's: MuJoCo's own list still draws the floor)
                made = False
            if not made:
                self._usable = False
                return False
        floor.dataid = self._list - self._base - 1  # renderGeom draws list basePlane + dataid + 1
        return True
