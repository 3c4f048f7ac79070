"""The N-body aggregation model at the command line: ``cranberry simulate``, the LAMMPS export and the paper's simulation figures."""
