"""The cluster scenes' model fit: the (A, Bo) sweep as parallel `cranberry simulate` jobs.

Included from the main Snakefile (which defines RESULTS, KNOWN and the
`track` and `analyze` rules). The `track` stage of a cluster scene writes,
beside detections.csv, the simulation's start: {RESULTS}/<scene>/sim/init.csv
(the first frame's centres in R) and sim/args.txt (the `cranberry simulate`
options: boom, duration, snapshots). `cluster_simulate` runs one sweep point
(grid pipeline.kinds.cluster.fit.SWEEP_A x SWEEP_BOND) into
{RESULTS}/<scene>/sweep/A<A>_Bo<Bo>/; `cluster_sweep` collects the points'
run.json into sweep/sweep.csv, which `analyze` needs: it reads the points'
trajectories for the cost landscape and refines the best point itself.
"""

import os
import re

from pipeline.kinds.cluster.fit import SIM_DIR, SWEEP_A, SWEEP_BOND, SWEEP_DIR, sweep_name


CLUSTER_POINTS = {sweep_name(a, b): (a, b) for a in SWEEP_A for b in SWEEP_BOND}


wildcard_constraints:
    cpoint="|".join(re.escape(p) for p in CLUSTER_POINTS),


rule cluster_simulate:
    conda:
        "../envs/cranberry.yaml"
    input:
        detections=f"{RESULTS}/{{scene}}/detections.csv",
    output:
        run=f"{RESULTS}/{{scene}}/{SWEEP_DIR}/{{cpoint}}/run.json",
        trajectory=f"{RESULTS}/{{scene}}/{SWEEP_DIR}/{{cpoint}}/trajectory.npz",
    params:
        args=lambda w: f"{RESULTS}/{w.scene}/{SIM_DIR}/args.txt",
        init=lambda w: f"{RESULTS}/{w.scene}/{SIM_DIR}/init.csv",
        A=lambda w: CLUSTER_POINTS[w.cpoint][0],
        bond=lambda w: CLUSTER_POINTS[w.cpoint][1],
        out=lambda w, output: os.path.dirname(output.run),
    threads: 1
    log:
        f"{RESULTS}/logs/cluster_simulate/{{scene}}/{{cpoint}}.log",
    benchmark:
        f"{RESULTS}/bench/rules/cluster_simulate/{{scene}}/{{cpoint}}.tsv"
    shell:
        "cranberry simulate $(cat {params.args:q}) --init {params.init:q} --A {params.A} --bond {params.bond} --threads {threads}"
        " --out {params.out:q} > {log:q} 2>&1"


rule cluster_sweep:
    conda:
        "../envs/cranberry.yaml"
    input:
        lambda w: [f"{RESULTS}/{w.scene}/{SWEEP_DIR}/{p}/run.json" for p in CLUSTER_POINTS],
    output:
        f"{RESULTS}/{{scene}}/{SWEEP_DIR}/sweep.csv",
    log:
        f"{RESULTS}/logs/cluster_sweep/{{scene}}.log",
    benchmark:
        f"{RESULTS}/bench/rules/cluster_sweep/{{scene}}.tsv"
    shell:
        "cranberry simulate --collect {input:q} --out {output:q} > {log:q} 2>&1"
