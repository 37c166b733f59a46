"""SPH smoothing kernels of support radius h (W = 0 for r ≥ h), 2D and 3D.

- ``CubicSpline`` (Monaghan 1992, the form of SPlisHSPlasH): q = r/h,
  W = σ [6(q³ - q²) + 1] for q ≤ ½, σ 2(1 - q)³ for ½ < q ≤ 1, with
  σ = 40/(7πh²) in 2D and 8/(πh³) in 3D.
- [MCG03] (Müller, Charypar, Gross 2003; REFERENCES §2): ``Poly6`` for density,
  the ``Spiky`` gradient for pressure, the ``Viscosity`` kernel's Laplacian.

Each kernel has ``w(r)`` and ``grad(x, r)`` (x the vector from the neighbour to the
particle, r = |x|); ``Viscosity`` has ``laplacian(r)``.
"""
import math
from dataclasses import dataclass

import taichi as ti


@dataclass(frozen=True)
class CubicSpline:
    dim: int
    h: float

    @property
    def sigma(self):
        return 40 / (7 * math.pi * self.h ** 2) if self.dim == 2 else 8 / (math.pi * self.h ** 3)

    @ti.func
    def w(self, r):
        q = r / self.h
        out = 0.0
        if q <= 0.5:
            out = self.sigma * (6 * (q * q * q - q * q) + 1)
        elif q < 1.0:
            out = self.sigma * 2 * (1 - q) ** 3
        return out

    @ti.func
    def grad(self, x, r):
        q = r / self.h
        d = 0.0
        if r > 1e-9 * self.h and q < 1.0:
            if q <= 0.5:
                d = self.sigma / self.h * 6 * (3 * q * q - 2 * q)
            else:
                d = -self.sigma / self.h * 6 * (1 - q) ** 2
            d /= r
        return d * x


@dataclass(frozen=True)
class Poly6:
    dim: int
    h: float

    @property
    def sigma(self):
        return 4 / (math.pi * self.h ** 8) if self.dim == 2 else 315 / (64 * math.pi * self.h ** 9)

    @ti.func
    def w(self, r):
        out = 0.0
        if r < self.h:
            out = self.sigma * (self.h * self.h - r * r) ** 3
        return out


@dataclass(frozen=True)
class Spiky:
    dim: int
    h: float

    @property
    def sigma(self):
        return 30 / (math.pi * self.h ** 5) if self.dim == 2 else 45 / (math.pi * self.h ** 6)

    @ti.func
    def grad(self, x, r):
        d = 0.0
        if r > 1e-9 * self.h and r < self.h:
            d = -self.sigma * (self.h - r) ** 2 / r
        return d * x


@dataclass(frozen=True)
class Viscosity:
    dim: int
    h: float

    @property
    def sigma(self):
        return 40 / (math.pi * self.h ** 5) if self.dim == 2 else 45 / (math.pi * self.h ** 6)

    @ti.func
    def laplacian(self, r):
        out = 0.0
        if r < self.h:
            out = self.sigma * (self.h - r)
        return out
