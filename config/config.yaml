# Workflow settings, checked against config/schema.yaml (which documents every key) when Snakemake starts.
# Where the scene folders are and where results go (paths relative to the repository root).
scenes_dir: videos
results_dir: results
# The cluster scenes' model fit (rules/cluster.smk): one `cranberry simulate` per (A, Bo) point of this grid,
# from the video's first frame; the fit reads the points from their sweep.csv and refines the best one.
# Geometric grids (numpy.geomspace(0.3, 3, 5) and (3, 30, 5), rounded to 4 decimals): the grid that a
# standalone `cranberry analyze` of a cluster scene sweeps, so both give the same numbers.
cluster:
  sweep:
    A: [0.3, 0.5335, 0.9487, 1.687, 3.0]          # Morse well depth A
    bond: [3.0, 5.3348, 9.4868, 16.8702, 30.0]    # Bond number Bo
