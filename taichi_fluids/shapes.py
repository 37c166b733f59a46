"""Signed-distance shapes for regions and obstacles, shared by both methods.

Every shape maps points of shape (..., dim) in metres to signed distances
(negative inside) with numpy, and gives a bounding box so the scene can check
regions for emptiness and overlap. 2D shapes extrude along z in 3D scenes.
"""

from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from .errors import SceneError, number

LENGTH_MAX = 1e6  # m: the largest coordinate or length of a shape


def _vec(name, value, dims=(2, 3)):
    if isinstance(value, str) or not hasattr(value, "__len__") or len(value) not in dims:
        raise SceneError(f"{name}={value!r} needs {' or '.join(map(str, dims))} entries (m)")
    return tuple(number(f"{name}[{a}]", x, "m", high=LENGTH_MAX) for a, x in enumerate(value))


class Shape:
    """Base: ``sdf(points)`` and ``bounds(dim)`` in metres."""

    def sdf(self, points):
        raise NotImplementedError

    def bounds(self, dim):
        raise NotImplementedError

    def inside(self, points):
        return self.sdf(points) < 0.0

    def meeting(self, size, periodic=()):
        """The shape as the initial profile of a domain [0, size] sees it (``periodic``:
        per axis, whether it wraps): a face on a wall (or beyond it) is no interface,
        nor are the faces of a box spanning a periodic axis; a box moves such faces out
        of reach, other shapes stay as they are."""
        return self


@dataclass(frozen=True)
class Box(Shape):
    """Axis-aligned box between corners ``lo`` and ``hi``."""

    lo: tuple
    hi: tuple

    def __post_init__(self):
        object.__setattr__(self, "lo", _vec("Box.lo", self.lo))
        object.__setattr__(self, "hi", _vec("Box.hi", self.hi))
        if len(self.lo) != len(self.hi) or any(a >= b for a, b in zip(self.lo, self.hi)):
            raise SceneError(f"Box needs lo < hi in every axis, got lo={self.lo}, hi={self.hi}")

    def sdf(self, points):
        d = len(self.lo)
        p = points[..., :d]
        centre = (np.array(self.lo) + np.array(self.hi)) / 2
        half = (np.array(self.hi) - np.array(self.lo)) / 2
        q = np.abs(p - centre) - half
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
        return outside + np.minimum(q.max(axis=-1), 0.0)

    def bounds(self, dim):
        return _extrude(self.lo, self.hi, dim)

    def meeting(self, size, periodic=()):
        lo, hi = list(self.lo), list(self.hi)
        for d in range(min(len(lo), len(size))):
            reach, slack = 2 * size[d], 1e-9 * size[d]
            low, high = lo[d] <= slack, hi[d] >= size[d] - slack
            if d < len(periodic) and periodic[d]:  # a seam is an interface unless the box spans it
                low = high = low and high
            if low:
                lo[d] = min(lo[d], -reach)
            if high:
                hi[d] = max(hi[d], size[d] + reach)
        return Box(tuple(lo), tuple(hi))


@dataclass(frozen=True)
class Sphere(Shape):
    """Sphere (3D) or circle (2D) of ``radius`` around ``center``."""

    center: tuple
    radius: float

    def __post_init__(self):
        object.__setattr__(self, "center", _vec("Sphere.center", self.center))
        object.__setattr__(self, "radius", number("Sphere.radius", self.radius, "m", 0, high=LENGTH_MAX))

    def sdf(self, points):
        d = len(self.center)
        return np.linalg.norm(points[..., :d] - np.array(self.center), axis=-1) - self.radius

    def bounds(self, dim):
        c = np.array(self.center)
        return _extrude(tuple(c - self.radius), tuple(c + self.radius), dim)


Circle = Sphere


@dataclass(frozen=True)
class Wedge(Shape):
    """Isosceles triangle with its sharp edge at ``tip`` pointing along ``direction``
    (default +y), ``height`` from tip to base and ``half_angle`` in degrees; a
    triangular prism along z in 3D."""

    tip: tuple
    height: float
    half_angle: float = 20.0
    direction: tuple = (0.0, 1.0)

    def __post_init__(self):
        object.__setattr__(self, "tip", _vec("Wedge.tip", self.tip, dims=(2,)))
        object.__setattr__(self, "height", number("Wedge.height", self.height, "m", high=LENGTH_MAX))
        object.__setattr__(self, "half_angle", number("Wedge.half_angle", self.half_angle, "degrees"))
        if not self.height > 0 or not 0 < self.half_angle < 90:
            raise SceneError(
                "Wedge needs height > 0 and 0 < half_angle < 90 degrees, got "
                f"height={self.height}, half_angle={self.half_angle}"
            )
        d = np.array(_vec("Wedge.direction", self.direction, dims=(2,)))
        if not np.linalg.norm(d) > 0:
            raise SceneError("Wedge.direction must be a non-zero 2D vector")

    def vertices(self):
        d = np.array(self.direction) / np.linalg.norm(self.direction)
        n = np.array([-d[1], d[0]])
        tip = np.array(self.tip)
        base = tip - self.height * d
        half_width = self.height * np.tan(np.radians(self.half_angle))
        return np.array([tip, base + half_width * n, base - half_width * n])

    def sdf(self, points):
        return _polygon_sdf(points[..., :2], self.vertices())

    def bounds(self, dim):
        v = self.vertices()
        return _extrude(tuple(v.min(axis=0)), tuple(v.max(axis=0)), dim)


@dataclass(frozen=True)
class SDF(Shape):
    """Any signed-distance function ``fn(points) -> distances`` (negative inside);
    ``lo``/``hi`` bound it (the whole domain when omitted)."""

    fn: Callable
    lo: Optional[tuple] = None
    hi: Optional[tuple] = None

    def sdf(self, points):
        d = np.asarray(self.fn(points), dtype=float)
        if d.shape != points.shape[:-1]:
            raise SceneError(
                f"SDF function returned shape {d.shape} for points of shape "
                f"{points.shape}; it must return one distance per point"
            )
        return d

    def bounds(self, dim):
        if self.lo is None or self.hi is None:
            return None
        return _extrude(self.lo, self.hi, dim)


def _extrude(lo, hi, dim):
    lo, hi = list(lo), list(hi)
    while len(lo) < dim:
        lo.append(-np.inf)
        hi.append(np.inf)
    return np.array(lo[:dim]), np.array(hi[:dim])


def _polygon_sdf(p, vertices):
    """Exact signed distance to a simple polygon (Inigo Quilez's winding form)."""
    d = np.full(p.shape[:-1], np.inf)
    inside = np.zeros(p.shape[:-1], dtype=bool)
    for i in range(len(vertices)):
        a, b = vertices[i], vertices[i - 1]
        e = b - a
        w = p - a
        t = np.clip((w @ e) / (e @ e), 0.0, 1.0)
        d = np.minimum(d, np.linalg.norm(w - t[..., None] * e, axis=-1))
        c1 = p[..., 1] >= a[1]
        c2 = p[..., 1] < b[1]
        c3 = e[0] * w[..., 1] > e[1] * w[..., 0]
        flip = (c1 & c2 & c3) | (~c1 & ~c2 & ~c3)
        inside ^= flip
    return np.where(inside, -d, d)
