"""Velocity sets: D2Q9 and D3Q19 for the flow (Qian, d'Humières, Lallemand
1992), D2Q5 and D3Q7 for advected concentrations, whose equilibrium is linear
in u.

Each lattice keeps its velocities ``c``, weights ``w``, opposite directions
``opp``, per axis the mirror direction used by free-slip walls, and its c_s²,
all as plain Python values so kernels unroll over them with ``ti.static``.
D2Q9, D3Q19 and D2Q5 have c_s² = 1/3, D3Q7 (rest weight 1/4) has 1/4.
"""

from dataclasses import dataclass
from fractions import Fraction
from itertools import product

CS2 = 1.0 / 3.0


@dataclass(frozen=True)
class Lattice:
    name: str
    dim: int
    c: tuple  # Q velocity vectors, integer components
    w: tuple  # Q weights (float)
    opp: tuple  # opp[i]: index of -c[i]
    mirror: tuple  # mirror[d][i]: index of c[i] with component d negated
    cs2: float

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
        tuple(index[tuple(-x if k == d else x for k, x in enumerate(v))] for v in c) for d in range(dim)
    )
    cs2 = float(sum(wi * v[0] ** 2 for wi, v in zip(w, c)))
    return Lattice(name, dim, c, w, opp, mirror, cs2)


def _d2q9(v):
    n = sum(abs(x) for x in v)
    return (Fraction(4, 9), Fraction(1, 9), Fraction(1, 36))[n]


def _d3q19(v):
    n = sum(abs(x) for x in v)
    return (Fraction(1, 3), Fraction(1, 18), Fraction(1, 36), None)[n]


def _d2q5(v):
    n = sum(abs(x) for x in v)
    return (Fraction(1, 3), Fraction(1, 6), None)[n]


def _d3q7(v):
    n = sum(abs(x) for x in v)
    return (Fraction(1, 4), Fraction(1, 8), None, None)[n]


D2Q9 = _build("D2Q9", 2, _d2q9)
D3Q19 = _build("D3Q19", 3, _d3q19)
D2Q5 = _build("D2Q5", 2, _d2q5)
D3Q7 = _build("D3Q7", 3, _d3q7)


def for_dim(dim):
    """The lattice used for Navier-Stokes in ``dim`` dimensions."""
    return {2: D2Q9, 3: D3Q19}[dim]


def scalar_for_dim(dim):
    """The lattice used for concentrations in ``dim`` dimensions."""
    return {2: D2Q5, 3: D3Q7}[dim]
