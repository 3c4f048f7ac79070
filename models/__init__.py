"""Pure physics of the cranberry bog (Barotta & Barotta).

Functions of numbers and arrays only, in SI units unless a module states the
paper's dimensionless units. Nothing here reads files, pixels or videos.

Modules
-------
rise        rising berry: drag, buoyancy, added mass (paper Sec. II)
floating    floating berry: buoyancy cubic and surface tension (paper Sec. III)
buoyancy    the buoyancy cubic alone (h/R against the density ratio), without the meniscus
pile        angle of repose: friction and the geometric limit (paper, Fig. 6)
water       water density, viscosity and surface tension against temperature
aggregation N-body model of berries aggregating inside a boom (paper Sec. IV)
constants   physical constants and the paper's default parameters
"""
