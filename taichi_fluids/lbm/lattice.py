"""Velocity sets D2Q9 and D3Q19 (Qian, d'Humières, Lallemand 1992).

Each lattice keeps its velocities ``c``, weights ``w``, opposite directions
``opp`` and, per axis, the mirror direction used by free-slip walls, all as
plain Python tuples so kernels unroll over them with ``ti.static``.
Sound speed c_s² = 1/3 for both.
"""
from dataclasses import dataclass
from fractions import Fraction
from itertools import product

CS2 = 1.0 / 3.0


@dataclass(frozen=True)
class Lattice:
    name: str
    dim: int
    c: tuple        # Q velocity vectors, integer components
    w: tuple        # Q weights (float)
    opp: tuple      # opp[i]: index of -c[i]
    mirror: tuple   # mirror[d][i]: index of c[i] with component d negated

    @property
    def q(self):
        return len(self.c)

    @property
    def bytes_per_cell(self):
        """f32 bytes moved per cell per step with two lattices (read Q, write Q)."""
        return 2 * 4 * self.q


def _build(name, dim, weight_of):
    c = tuple(v for v in product((0, 1, -1), repeat=dim) if weight_of(v) is not None)
    c = tuple(sorted(c, key=lambda v: (sum(abs(x) for x in v), [-x for x in v])))
    w = tuple(float(weight_of(v)) for v in c)
    index = {v: i for i, v in enumerate(c)}
    opp = tuple(index[tuple(-x for x in v)] for v in c)
    mirror = tuple(
        tuple(index[tuple(-x if k == d else x for k, x in enumerate(v))] for v in c)
        for d in range(dim))
    return Lattice(name, dim, c, w, opp, mirror)


def _d2q9(v):
    n = sum(abs(x) for x in v)
    return (Fraction(4, 9), Fraction(1, 9), Fraction(1, 36))[n]


def _d3q19(v):
    n = sum(abs(x) for x in v)
    return (Fraction(1, 3), Fraction(1, 18), Fraction(1, 36), None)[n]


D2Q9 = _build("D2Q9", 2, _d2q9)
D3Q19 = _build("D3Q19", 3, _d3q19)


def for_dim(dim):
    """The lattice used for Navier-Stokes in ``dim`` dimensions."""
    return {2: D2Q9, 3: D3Q19}[dim]
