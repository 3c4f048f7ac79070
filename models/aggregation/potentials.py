"""Pair and confinement potentials of the aggregation model, and their cut-off.

Dimensionless units of the paper (Barotta & Barotta, "The physics of
cranberry bogs", Sec. IV): lengths in the berry radius R, time in the viscous
time tau, energies in the unit that makes the equation of motion

    x_i'' + x_i' = -sum_j grad U(|x_i - x_j|) - grad U_conf(|x_i|)

free of constants. The pair potential is the Morse potential (the paper's
Eq. for U, its Fig. 4c)

    U(r) = A (1 - exp(-sqrt(Bo) (r - 2)))**2,

with its minimum at contact r = 2, and the boom (confining ring) potential is

    U_conf(r) = B tanh(sqrt(Bo) (r + 1 - R_conf)),

whose force -dU_conf/dr = -B sqrt(Bo) sech^2(...) points inward and peaks
where the berry's edge touches the boom (r + 1 = R_conf).

Cut-off
-------
The Morse tail is cut at ``r_cut`` and *force shifted*,

    U_s(r) = U(r) - U(r_cut) - (r - r_cut) U'(r_cut)   for r < r_cut, else 0,

so that both energy and force are continuous at ``r_cut`` (this is LAMMPS's
``pair_style morse/smooth/linear``). :func:`cutoff_radius` chooses ``r_cut``
so that |U'(r_cut)| equals a force tolerance ``force_tol``. Then the error of
each pair force against the uncut Morse force is at most ``force_tol`` for
every r (inside: exactly |U'(r_cut)|; outside: |U'(r)| < |U'(r_cut)| because
the tail decreases monotonically beyond the inflection point), so the error of
the force on one berry is at most ``force_tol`` times its number of
neighbours within the cut plus the sum of the (exponentially small) tail
beyond it; :func:`tail_force_bound` gives that bound.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from models.constants import BOND_NUMBER, BOOM_B, MORSE_A

#: Densest packing fraction of equal discs in the plane, pi / sqrt(12).
HEX_PACKING = np.pi / np.sqrt(12.0)
#: largest boom radius (R): beyond ~1e15 R float64 positions cannot resolve a berry; 1e6 R keeps 1e-10 R
MAX_BOOM_RADIUS = 1e6


def morse_energy(r, A=MORSE_A, bond=BOND_NUMBER):
    """Morse pair energy U(r) = A (1 - exp(-sqrt(Bo) (r - 2)))**2 (uncut)."""
    y = np.exp(-np.sqrt(bond) * (np.asarray(r, dtype=float) - 2.0))
    return A * (1.0 - y) ** 2


def morse_derivative(r, A=MORSE_A, bond=BOND_NUMBER):
    """dU/dr = 2 A sqrt(Bo) y (1 - y), y = exp(-sqrt(Bo) (r - 2)); > 0 means attraction."""
    s = np.sqrt(bond)
    y = np.exp(-s * (np.asarray(r, dtype=float) - 2.0))
    return 2.0 * A * s * y * (1.0 - y)


def morse_curvature(r, A=MORSE_A, bond=BOND_NUMBER):
    """d2U/dr2 = 2 A Bo y (2 y - 1); equals 2 A Bo at contact r = 2."""
    y = np.exp(-np.sqrt(bond) * (np.asarray(r, dtype=float) - 2.0))
    return 2.0 * A * bond * y * (2.0 * y - 1.0)


def boom_energy(r, boom_radius, B=BOOM_B, bond=BOND_NUMBER):
    """Confinement energy U_conf(r) = B tanh(sqrt(Bo) (r + 1 - R_conf)) of one berry at radius r."""
    return B * np.tanh(np.sqrt(bond) * (np.asarray(r, dtype=float) + 1.0 - boom_radius))


def boom_derivative(r, boom_radius, B=BOOM_B, bond=BOND_NUMBER):
    """dU_conf/dr = B sqrt(Bo) sech^2(sqrt(Bo) (r + 1 - R_conf)) >= 0 (the force points inward)."""
    s = np.sqrt(bond)
    e = np.exp(-2.0 * np.abs(s * (np.asarray(r, dtype=float) + 1.0 - boom_radius)))
    return B * s * 4.0 * e / (1.0 + e) ** 2


def cutoff_radius(A=MORSE_A, bond=BOND_NUMBER, force_tol=1e-6):
    """Radius beyond the Morse inflection point where |dU/dr| equals ``force_tol``.

    Solves 2 A sqrt(Bo) y (1 - y) = force_tol for the small root
    y = (1 - sqrt(1 - 2 force_tol / (A sqrt(Bo)))) / 2, r = 2 - ln(y) / sqrt(Bo).

    Raises
    ------
    ValueError
        If ``force_tol`` is not positive or not below the peak attraction A sqrt(Bo) / 2.
    """
    s = np.sqrt(bond)
    peak = A * s / 2.0
    if not 0.0 < force_tol < peak:
        raise ValueError(f"force_tol={force_tol} must lie in (0, A*sqrt(Bo)/2={peak:g})")
    q = 2.0 * force_tol / (A * s)
    y = 0.5 * q / (1.0 + np.sqrt(1.0 - q))  # (1 - sqrt(1 - q)) / 2 without cancellation
    return 2.0 - np.log(y) / s


def tail_force_bound(A, bond, r_cut, density):
    """Upper bound on the force on a berry from all pairs beyond ``r_cut``.

    For a uniform number density ``density`` (berries per unit area), the
    neglected tail is at most integral_{r_cut}^inf |U'(r)| 2 pi r density dr
    <= 2 A sqrt(Bo) * 2 pi density * exp(-s (r_cut - 2)) (r_cut / s + 1 / s^2)
    (no cancellation between directions assumed).
    """
    s = np.sqrt(bond)
    return 2.0 * A * s * 2.0 * np.pi * density * np.exp(-s * (r_cut - 2.0)) * (r_cut / s + 1.0 / s**2)


@dataclass(frozen=True)
class Model:
    """Parameters of the dimensionless aggregation model and its force-shifted cut.

    Parameters
    ----------
    A : float
        Depth of the Morse well (the paper's A), energy units.
    bond : float
        Bond number Bo; sqrt(Bo) is the inverse range of both potentials, 1/R.
    B : float
        Strength of the boom potential.
    force_tol : float
        Pair-force error allowed by the cut (see the module docstring).
    """

    A: float = MORSE_A
    bond: float = BOND_NUMBER
    B: float = BOOM_B
    force_tol: float = 1e-6

    def __post_init__(self):
        for name in ("A", "bond"):
            if not np.isfinite(getattr(self, name)) or getattr(self, name) <= 0:
                raise ValueError(f"{name}={getattr(self, name)} must be positive and finite")
        if not np.isfinite(self.B) or self.B < 0:
            raise ValueError(f"B={self.B} must be non-negative and finite")
        with np.errstate(all="ignore"):  # a huge A or Bo overflows here: the check below refuses it
            reach = self.s * (self.r_cut - 2.0)
        if not reach <= 48.0:
            raise ValueError(
                f"force_tol={self.force_tol} is too small for A={self.A}: the cut would lie "
                "beyond sqrt(Bo) (r - 2) = 48, outside the force kernel's exp range"
            )

    @property
    def s(self) -> float:
        """Inverse range sqrt(Bo)."""
        return float(np.sqrt(self.bond))

    @property
    def r_cut(self) -> float:
        """Cut-off radius of the Morse pair force (:func:`cutoff_radius`)."""
        return float(cutoff_radius(self.A, self.bond, self.force_tol))

    @property
    def shift_force(self) -> float:
        """U'(r_cut), subtracted from every pair force inside the cut."""
        return float(morse_derivative(self.r_cut, self.A, self.bond))

    @property
    def shift_energy(self) -> float:
        """U(r_cut), subtracted from every pair energy inside the cut."""
        return float(morse_energy(self.r_cut, self.A, self.bond))

    def pair_energy(self, r):
        """Force-shifted pair energy U_s(r) (zero beyond the cut)."""
        r = np.asarray(r, dtype=float)
        u = morse_energy(r, self.A, self.bond) - self.shift_energy - (r - self.r_cut) * self.shift_force
        return np.where(r < self.r_cut, u, 0.0)

    def contact_stiffness(self, r_min=2.0) -> float:
        """Largest pair curvature expected: at ``r_min`` (any value; e.g. the closest initial pair) or at the
        overlap the boom can force, whichever is closer.

        The boom pushes a berry inward with at most B sqrt(Bo); the contact
        that balances it has Morse repulsion -U'(r) = B sqrt(Bo), i.e.
        y = (1 + sqrt(1 + 2 B / A)) / 2, so the stiffness there bounds the
        stiffness of a jammed packing squeezed by the boom.
        """
        y_jam = 0.5 * (1.0 + np.sqrt(1.0 + 2.0 * self.B / self.A))
        r_jam = 2.0 - np.log(y_jam) / self.s
        return float(max(morse_curvature(min(r_min, r_jam), self.A, self.bond), 2.0 * self.A * self.bond))

    def stable_dt(self, r_min=2.0, safety=0.2) -> float:
        """Time step ``safety / omega_max`` from the stiffest mode of the model.

        omega_max^2 = 6 k_pair + k_boom: 6 k is the top of the phonon band of a
        triangular lattice of springs k (the contact stiffness of
        :meth:`contact_stiffness`), and k_boom = B Bo 4/(3 sqrt 3) is the
        largest curvature of the tanh boom. Velocity Verlet is stable for
        omega dt < 2, so ``safety`` = 0.2 leaves a factor 10 and resolves the
        oscillations. The drag is integrated exactly and sets no limit.
        """
        k_boom = self.B * self.bond * 4.0 / (3.0 * np.sqrt(3.0))
        omega = np.sqrt(6.0 * self.contact_stiffness(r_min) + k_boom)
        return float(safety / omega)


@dataclass(frozen=True)
class Boom:
    """Boom radius schedule R_conf(t) = R0 + (R1 - R0) min(t / t_shrink, 1) (units of R, tau).

    A fixed boom has ``final=None`` (R1 = R0, t_shrink = inf); the paper's
    Fig. 5b halves the radius over t = 0-200.
    """

    radius: float
    final: float | None = None
    shrink_time: float | None = None

    def __post_init__(self):
        if not (np.isfinite(self.radius) and self.radius > 1.0):
            raise ValueError(f"boom radius={self.radius} must exceed the berry radius 1")
        if (self.final is None) != (self.shrink_time is None):
            raise ValueError("boom final radius and shrink time must be given together")
        if max(self.radius, self.final or 0.0) > MAX_BOOM_RADIUS:
            raise ValueError(f"boom radius={max(self.radius, self.final or 0.0):g} is more than {MAX_BOOM_RADIUS:g} R")
        if self.final is not None and not (self.final > 1.0 and self.shrink_time > 0):
            raise ValueError(
                f"boom final radius={self.final} must exceed 1 and shrink time={self.shrink_time} be positive"
            )

    @property
    def r1(self) -> float:
        """Final radius R1."""
        return float(self.radius if self.final is None else self.final)

    @property
    def t_shrink(self) -> float:
        """Shrink time (inf for a fixed boom)."""
        return float(np.inf if self.shrink_time is None else self.shrink_time)

    def at(self, t):
        """R_conf(t)."""
        return self.radius + (self.r1 - self.radius) * np.minimum(np.asarray(t, dtype=float) / self.t_shrink, 1.0)

    @property
    def speed(self) -> float:
        """Shrink speed (R0 - R1) / t_shrink (R / tau; 0 for a fixed boom)."""
        return float((self.radius - self.r1) / self.t_shrink)

    def fixed_after(self, t: float) -> bool:
        """Whether R_conf no longer changes from time ``t`` on."""
        return self.r1 == self.radius or t >= self.t_shrink


#: boom_drag_ratio above which a shrinking boom is expected to let berries through (see there)
LEAK_RATIO = 0.1


def boom_drag_ratio(n: int, boom: Boom, model: Model) -> float:
    """P = n_0 R0 v / (B sqrt(Bo)): the viscous drag a shrinking boom must beat against its peak force.

    n_0 = N / (pi R0^2) is the raft's number density (1/R^2) and v = (R0 - R1) /
    t_shrink the boom's speed (R / tau): berries swept over a depth ~R0 per unit
    length of boom, each dragged at v (unit drag coefficient in these units),
    against the boom's force per berry, capped at B sqrt(Bo) (the tanh's
    steepest slope). A dimensionless estimate, not a bound; 0 for a fixed boom.
    On Fig. 5(b)'s schedule scaled to N berries (R0 = 40 sqrt(N / 300),
    R1 = R0 / 2, t_shrink = 200; ``benchmarks/bench_boom_leak.py``) nobody
    escaped at P = 0.0076 (N = 300), 0.076 (3000, and 1e4 with the boom 3.33x
    slower: one berry), while 2.5 % did at P = 0.25 (1e4), 29 % at 0.76 (3e4)
    and 74 % at 25 (1e6): :data:`LEAK_RATIO` = 0.1 lies between.
    """
    if boom.final is None:
        return 0.0
    return float(n * boom.speed / (np.pi * boom.radius * model.B * model.s)) if model.B > 0 else float("inf")
