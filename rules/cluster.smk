"""The cluster scenes' model fit: the (A, Bo) sweep as parallel `cranberry simulate` jobs.

Included from the main Snakefile; rules/common.smk defines RESULTS, one_of,
SIM_DIR, SWEEP_DIR and the sweep's points CLUSTER_POINTS. The Snakefile's
`track_cluster` tracks a cluster scene and writes, beside detections.csv,
the simulation's start: {RESULTS}/<scene>/sim/init.csv (the first frame's
centres in R) and sim/args.txt (the other `cranberry simulate` options:
boom, duration, snapshots). `cluster_simulate` runs one row of config
`cluster: sweep:` (A x bond: one A, every bond) from them into
{RESULTS}/<scene>/sweep/A<A>_Bo<Bo>/; `cluster_sweep` collects the points'
run.json into sweep/sweep.csv. `analyze` reads that table (the grid is its
rows), the points' trajectories for the cost landscape, and refines the best
point itself.
"""


wildcard_constraints:
    crow=one_of(CLUSTER_ROWS),


localrules:
    cluster_sweep,


rule cluster_simulate:
    # one row of the grid (A fixed, every bond) per job, the points one after the other in one process: a
    # point's own run is ~0.3 s at 60 berries, a process's start-up and kernel loading ~2 s
    priority: CHAIN_PRIORITY
    conda:
        "../envs/cranberry.yaml"
    input:
        init=f"{RESULTS}/{{scene}}/{SIM_DIR}/init.csv",
        options=f"{RESULTS}/{{scene}}/{SIM_DIR}/args.txt",
        kernels=KERNELS,
    output:
        run=row_files("run.json"),
        trajectory=row_files("trajectory.npz"),
    params:
        A=lambda w: CLUSTER_ROWS[w.crow],
        bonds=" ".join(str(b) for b in _GRID["bond"]),
        out=f"{RESULTS}/{{scene}}/{SWEEP_DIR}",
    threads: 1
    log:
        f"{RESULTS}/logs/cluster_simulate/{{scene}}/A{{crow}}.log",
    benchmark:
        f"{RESULTS}/bench/rules/cluster_simulate/{{scene}}/A{{crow}}.tsv"
    shell:
        "cranberry simulate --options-file {input.options:q} --init {input.init:q} --A {params.A} --bond {params.bonds}"
        " --grid --threads {threads} --out {params.out:q} > {log:q} 2>&1"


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
