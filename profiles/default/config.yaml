# Local runs (`snakemake --profile profiles/default`): every core of this machine, safe re-runs.
cores: all
# a half-written output of an interrupted run is redone, never trusted
rerun-incomplete: true
# one unreadable video does not stop the rest of the section (its scene is listed in the report)
keep-going: true
printshellcmds: true
latency-wait: 5
# memory per rule (MB) so that `--resources mem_mb=N` can cap parallel jobs on a small machine
set-resources:
  track:
    mem_mb: 1000
  track_cluster:
    mem_mb: 1000
  analyze:
    mem_mb: 1000
