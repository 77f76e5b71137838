"""Colour and depth of a MuJoCo camera from one OpenGL context kept for a world's whole life.

``mujoco.Renderer`` makes a GL context of its own each time it is built, and the first frame
drawn in a new context compiles its shaders: with Mesa's llvmpipe that was about 290 ms of a
new object's first capture, for a 400×400 crop that then renders in about 60 ms. Here the GL
context is made once; rendering contexts (a model's meshes and textures, and the settings MuJoCo
takes from its visual options and extent) are made one per image size, with an offscreen buffer
of exactly that size so that a small window does not clear and resolve the whole frame's buffer.
Models without meshes, textures, height fields, skins or flexes whose visual options and extent
are the same (every object of a session) hold nothing of their own in a rendering context, so
they share one (:func:`context_key`), and a scene: a new object's first capture then makes neither.
The pixels are ``mujoco.Renderer``'s: the same scene options and camera, the colour pass as it
draws, the depth pass with segmentation flags, and the depth buffer turned into metres the same
way (``tests/sim/test_mujoco_render.py`` compares them exactly).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

MIN_SCENE_GEOMS = 1_000
"""Geoms a scene holds at the least. ``mujoco.Renderer`` allocates 10,000, which took about 21 ms
of every model change (a new object); a scene that fills up is made again twice as large and
drawn again (:meth:`RgbdRenderer._update`), so no geom is ever left out."""


def metric_depth_m(model: Any, ndc_depth: NDArray[np.float32], orthographic: bool) -> NDArray[np.float32]:
    """Distance along the camera's axis [m] from MuJoCo's reversed-Z depth buffer.

    The near and far planes are the model's ``znear`` and ``zfar`` times its extent, taken in
    float32 as OpenGL's frustum holds them; the division is done in float64 and the result
    rounded back to float32, as ``mujoco.Renderer`` does, so both give the same numbers.

    Args:
        model: The ``MjModel`` drawn.
        ndc_depth: The depth buffer as read (H, W), 1 at the near plane, 0 at the far one.
        orthographic: Whether the camera is orthographic (depth then maps linearly).

    Returns:
        Depth (H, W) float32 [m].
    """
    extent = model.stat.extent
    near_m = np.float32(model.vis.map.znear * extent)
    far_m = np.float32(model.vis.map.zfar * extent)
    z = ndc_depth.astype(np.float64)
    if orthographic:
        return (far_m - z * (far_m - near_m)).astype(np.float32)
    # glFrustum's third and fourth terms of the z row, then the reversed-Z remapping of both
    c = -(far_m + near_m) / (far_m - near_m)
    d = -(np.float32(2) * far_m * near_m) / (far_m - near_m)
    c_reversed = np.float32(-0.5) * c - np.float32(0.5)
    d_reversed = np.float32(-0.5) * d
    return (d_reversed / (z + c_reversed)).astype(np.float32)


def scene_capacity(model: Any) -> int:
    """Geoms a new scene of ``model`` is made for: four per model geom, :data:`MIN_SCENE_GEOMS` at the least."""
    return max(MIN_SCENE_GEOMS, 4 * int(model.ngeom))


OWN_CONTEXT = "own"


def context_key(model: Any) -> tuple[Any, ...]:
    """What a rendering context of ``model`` holds: models with equal keys can share one.

    A model with meshes, textures, height fields, skins or flexes uploads them into its
    contexts, which are its own (``("own", id(model))``, freed when another model is drawn).
    Any other model's context holds only what MuJoCo takes from the model's visual options
    (``vis``: quality, offscreen samples, shadow size, fog, line width...) and its extent, which
    make the key.
    """
    if model.nmesh or model.ntex or model.nhfield or model.nskin or model.nflex:
        return (OWN_CONTEXT, id(model))
    parts: list[Any] = ["shared", float(model.stat.extent), tuple(np.asarray(model.stat.center).tolist())]
    for group in ("global_", "quality", "headlight", "map", "scale", "rgba"):
        options = getattr(model.vis, group)
        for name in sorted(n for n in dir(options) if not n.startswith("_")):
            value = getattr(options, name)
            if not callable(value):
                parts.append((group, name, np.asarray(value).tolist().__repr__()))
    return tuple(parts)


class RgbdRenderer:
    """Draws a model's fixed camera in colour and depth at any size up to the model's offscreen limit.

    Args:
        mj: The ``mujoco`` module, imported with the GL backend chosen
            (:func:`~rtgrasp_robot.sim.mujoco_world.load_mujoco`).
    """

    def __init__(self, mj: Any) -> None:
        self._mj = mj
        self._gl: Any = None
        self._model: Any = None
        self._contexts: dict[tuple[Any, int, int], Any] = {}
        self._key: tuple[Any, ...] = ()
        self._shared_scenes: dict[tuple[Any, ...], Any] = {}
        self._scene: Any = None
        self._option: Any = None

    def render(self, model: Any, data: Any, camera: str, width_px: int, height_px: int) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
        """Colour and depth of ``camera`` as ``model``'s camera parameters are now.

        Args:
            model: The ``MjModel``; a new one frees the last one's rendering contexts.
            data: Its ``MjData``, as it should be drawn.
            camera: The fixed camera's name.
            width_px: Image width [px], at most the model's ``offwidth``.
            height_px: Image height [px], at most its ``offheight``.

        Returns:
            ``(colour (H, W, 3) uint8, depth (H, W) float32 [m])``, the image's top row first.

        Raises:
            ValueError: The camera does not exist, or the image is larger than the offscreen buffer.
        """
        mj = self._mj
        limit = (model.vis.global_.offwidth, model.vis.global_.offheight)
        if width_px > limit[0] or height_px > limit[1]:
            raise ValueError(f"a {width_px}x{height_px} image is larger than the model's {limit[0]}x{limit[1]} offscreen buffer")
        camera_id = mj.mj_name2id(model, mj.mjtObj.mjOBJ_CAMERA, camera)
        if camera_id < 0:
            raise ValueError(f"the model has no camera '{camera}'")
        if self._gl is None:
            self._gl = mj.GLContext(limit[0], limit[1])
        self._gl.make_current()
        if model is not self._model:
            self._use(model)
        context = self._context(width_px, height_px)
        view = mj.MjvCamera()
        view.type = mj.mjtCamera.mjCAMERA_FIXED
        view.fixedcamid = camera_id
        rect = mj.MjrRect(0, 0, width_px, height_px)
        color = np.empty((height_px, width_px, 3), dtype=np.uint8)
        ndc = np.empty((height_px, width_px), dtype=np.float32)
        self._draw(data, view, rect, context, segmented=False)
        mj.mjr_readPixels(color, None, rect, context)
        self._draw(data, view, rect, context, segmented=True)
        mj.mjr_readPixels(None, ndc, rect, context)
        depth = metric_depth_m(model, ndc, bool(self._scene.camera[0].orthographic))
        return np.flipud(color).copy(), np.flipud(depth).copy()

    def close(self) -> None:
        """Free the rendering contexts and the GL context (a later :meth:`render` makes new ones)."""
        if self._gl is not None:
            self._gl.make_current()
            self._free_contexts()
            self._gl.free()
        self._gl = self._model = self._scene = None
        self._shared_scenes.clear()

    # ------------------------------------------------------------------ parts
    def _use(self, model: Any) -> None:
        """Draw ``model`` from now on: the last model's own contexts go (shared ones stay); its
        scene is the one of its context key's models, if they hold nothing of their own, else a new one."""
        mj = self._mj
        for key in [k for k in self._contexts if k[0][0] == OWN_CONTEXT]:
            self._contexts.pop(key).free()
        self._model, self._key = model, context_key(model)
        scene = self._shared_scenes.get(self._key)
        if scene is None or scene.maxgeom < scene_capacity(model):
            scene = mj.MjvScene(model=model, maxgeom=scene_capacity(model))
            if self._key[0] != OWN_CONTEXT:
                self._shared_scenes[self._key] = scene
        self._scene = scene
        self._option = mj.MjvOption()

    def _context(self, width_px: int, height_px: int) -> Any:
        """A rendering context for the current model (its own or a shared one, :func:`context_key`) with an offscreen buffer of exactly this size."""
        mj, model = self._mj, self._model
        key = (self._key, width_px, height_px)
        if key not in self._contexts:
            limits = model.vis.global_.offwidth, model.vis.global_.offheight
            model.vis.global_.offwidth, model.vis.global_.offheight = width_px, height_px
            try:
                context = mj.MjrContext(model, mj.mjtFontScale.mjFONTSCALE_150.value)
            finally:
                model.vis.global_.offwidth, model.vis.global_.offheight = limits
            mj.mjr_setBuffer(mj.mjtFramebuffer.mjFB_OFFSCREEN.value, context)
            context.readDepthMap = mj.mjtDepthMap.mjDEPTH_ZEROFAR
            self._contexts[key] = context
        return self._contexts[key]

    def _draw(self, data: Any, view: Any, rect: Any, context: Any, *, segmented: bool) -> None:
        """Update the scene from ``data`` and draw it; segmented (flat ids) for the depth pass."""
        mj = self._mj
        scene = self._update(data, view)
        flags = scene.flags.copy()
        if segmented:
            scene.flags[mj.mjtRndFlag.mjRND_SEGMENT] = True
            scene.flags[mj.mjtRndFlag.mjRND_IDCOLOR] = True
        try:
            context.readDepthMap = mj.mjtDepthMap.mjDEPTH_ZEROFAR
            mj.mjr_setBuffer(mj.mjtFramebuffer.mjFB_OFFSCREEN.value, context)
            mj.mjr_render(rect, scene, context)
        finally:
            np.copyto(scene.flags, flags)

    def _update(self, data: Any, view: Any) -> Any:
        """The scene updated from ``data``, made again twice as large while it is full.

        MuJoCo drops the geoms past a scene's capacity: a full scene may have lost some, so it is
        never drawn.
        """
        mj = self._mj
        while True:
            scene = self._scene
            mj.mjv_updateScene(self._model, data, self._option, None, view, mj.mjtCatBit.mjCAT_ALL.value, scene)
            if scene.ngeom < scene.maxgeom:
                return scene
            self._scene = mj.MjvScene(model=self._model, maxgeom=2 * scene.maxgeom)
            if self._key[0] != OWN_CONTEXT:
                self._shared_scenes[self._key] = self._scene

    def _free_contexts(self) -> None:
        for context in self._contexts.values():
            context.free()
        self._contexts.clear()
