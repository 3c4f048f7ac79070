"""N-body simulation of cranberries aggregating on the water surface (the paper's Sec. IV).

Dimensionless model: x_i'' + x_i' = -sum_j grad U(|x_i - x_j|) - grad U_conf(|x_i|),
U(r) = A (1 - exp(-sqrt(Bo) (r - 2)))^2 (Morse), U_conf(r) = B tanh(sqrt(Bo) (r + 1 - R_conf(t)))
(the boom); lengths in berry radii R, time in the viscous time tau.

Typical use::

    from models.aggregation import Boom, Model, place_berries, simulate
    x0 = place_berries(150, 15.0, seed=1)
    result = simulate(x0, t_end=25.0, boom=Boom(15.0), model=Model(A=1, bond=10, B=10))
"""

from . import _vectors  # noqa: F401  (first: numba's vector width, before any kernel is compiled)
from .forces import ForceField, all_pairs_forces
from .integrators import SCHEMES, Dynamics, SimulationError
from .neighbors import NeighborList, check_skin
from .observables import (
    area_fraction,
    closest_distance,
    cluster_size_distribution,
    clusters,
    disc_overlap_area,
    escaped,
    kinetic_energy,
    pair_correlation,
    psi6,
)
from .placement import max_packable, place_berries
from .potentials import (
    HEX_PACKING,
    LEAK_RATIO,
    Boom,
    Model,
    boom_derivative,
    boom_drag_ratio,
    boom_energy,
    cutoff_radius,
    morse_curvature,
    morse_derivative,
    morse_energy,
    tail_force_bound,
)
from .simulation import INTEGRATORS, SERIES, SimulationResult, measure, simulate

__all__ = [
    "Boom",
    "Dynamics",
    "ForceField",
    "HEX_PACKING",
    "INTEGRATORS",
    "Model",
    "NeighborList",
    "SCHEMES",
    "SERIES",
    "SimulationError",
    "SimulationResult",
    "all_pairs_forces",
    "area_fraction",
    "escaped",
    "boom_derivative",
    "boom_energy",
    "check_skin",
    "closest_distance",
    "cluster_size_distribution",
    "clusters",
    "cutoff_radius",
    "disc_overlap_area",
    "kinetic_energy",
    "max_packable",
    "measure",
    "morse_curvature",
    "morse_derivative",
    "morse_energy",
    "pair_correlation",
    "place_berries",
    "psi6",
    "simulate",
    "tail_force_bound",
    "boom_drag_ratio",
    "LEAK_RATIO",
]
