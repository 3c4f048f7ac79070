# SLURM clusters (`snakemake --profile profiles/slurm`), through snakemake-executor-plugin-slurm
# (`python -m pip install -e ".[slurm]"`). One SLURM job per rule instance; the results folder must be
# on a file system shared by the login and compute nodes.
executor: slurm
jobs: 100
rerun-incomplete: true
keep-going: true
printshellcmds: true
# shared file systems can show a finished job's files late
latency-wait: 60
# Site settings: give your account and partition here (or on the command line), e.g.
#   default-resources: {slurm_account: "phys101", slurm_partition: "short", ...}
# A cluster without an accounting database needs `--slurm-status-command squeue` (and a long MinJobAge).
default-resources:
  mem_mb: 1000
  runtime: 15
  cpus_per_task: 1
# Per rule: memory (MB), wall-time limit (minutes) and threads. Tracking streams the video (peak memory
# is bounded, see benchmarks/bench_memory.py) and is the long step; the simulation rules of cluster
# scenes use several cores. The cheap steps (summary, report, figures_<kind>, cluster_sweep) are local
# rules: Snakemake runs them itself, not as SLURM jobs.
set-resources:
  track:
    mem_mb: 1500
    runtime: 60
  track_cluster:
    mem_mb: 1500
    runtime: 60
  analyze:
    mem_mb: 2000
    runtime: 30
  cluster_simulate:
    mem_mb: 2000
    runtime: 60
    cpus_per_task: 4
  summary:
    mem_mb: 500
    runtime: 10
  report:
    mem_mb: 1000
    runtime: 10
set-threads:
  track: 1
  track_cluster: 1
  analyze: 1
  cluster_simulate: 4
