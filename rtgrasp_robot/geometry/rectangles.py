"""Grasp rectangles: Cornell's four vertices and the (x, y, theta, w, h) form.

Cornell lists a rectangle as four vertices ``v0..v3``, one ``x y`` pair (pixels, x right, y down)
per line. We read them as GG-CNN and GR-ConvNet do, the methods the paper compares against:

- the first edge ``v0 -> v1`` runs along the gripper's closing direction; its length is the
  opening width ``w`` [px] (Cornell's README calls this edge "the orientation of the gripper
  plate");
- the second edge ``v1 -> v2`` has the length of the jaws, ``h`` [px];
- the centre ``(x, y)`` is the mean of the four vertices;
- ``theta`` is the first edge's angle from the image's +x axis, counter-clockwise as seen on
  screen (``atan2(-(y1 - y0), x1 - x0)``), folded into [-pi/2, pi/2): the same convention as
  RT-Grasp's theta (:mod:`rtgrasp_robot.answer`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.geometry.transforms import wrap_half_pi


@dataclass(frozen=True)
class GraspRect:
    """A grasp rectangle in image pixels.

    Attributes:
        x: Centre column [px].
        y: Centre row [px].
        theta_rad: Closing-axis angle, counter-clockwise on screen, in [-pi/2, pi/2) [rad].
        w: Opening width, along the closing axis [px].
        h: Jaw size, across it [px].
    """

    x: float
    y: float
    theta_rad: float
    w: float
    h: float

    @classmethod
    def from_vertices(cls, vertices: NDArray) -> GraspRect:
        """Read Cornell's four vertices (4, 2) as ``x, y`` pixel pairs."""
        v = np.asarray(vertices, dtype=float)
        edge = v[1] - v[0]
        return cls(
            x=float(v[:, 0].mean()),
            y=float(v[:, 1].mean()),
            theta_rad=wrap_half_pi(math.atan2(-edge[1], edge[0])),
            w=float(np.hypot(*edge)),
            h=float(np.hypot(*(v[2] - v[1]))),
        )

    def vertices(self) -> NDArray[np.float64]:
        """The four vertices (4, 2), in Cornell's order: the first edge along the closing axis."""
        c, s = math.cos(self.theta_rad), math.sin(self.theta_rad)
        along = np.array([c, -s]) * self.w / 2  # screen y points down
        across = np.array([s, c]) * self.h / 2
        centre = np.array([self.x, self.y])
        return np.array([centre - along - across, centre + along - across, centre + along + across, centre - along + across])

    def as_list(self) -> list[float]:
        """``[x, y, theta_rad, w, h]``."""
        return [self.x, self.y, self.theta_rad, self.w, self.h]


def rect_polygons(rects: NDArray) -> NDArray[np.float64]:
    """Vertices of many rectangles, (N, 4, 2), from rows ``[x, y, theta, w, h]``."""
    r = np.asarray(rects, dtype=float).reshape(-1, 5)
    c, s = np.cos(r[:, 2]), np.sin(r[:, 2])
    along = np.stack([c, -s], axis=1) * (r[:, 3:4] / 2)
    across = np.stack([s, c], axis=1) * (r[:, 4:5] / 2)
    centre = r[:, :2]
    return np.stack([centre - along - across, centre + along - across, centre + along + across, centre - along + across], axis=1)
