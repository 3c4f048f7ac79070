"""Parameter sweeps of the aggregation model: one `cranberry simulate` per point, then one table.

Included from the main Snakefile (which defines RESULTS and loads and
validates config/sweep.yaml); the points are every combination of its
`sweep:` lists, named like `n150_A1_Bo10_fixed15`. `sweep_collect` gathers
their run.json files into {RESULTS}/sweeps/sweep.csv. `kernels` compiles the
N-body kernels once, before any rule that simulates (they take KERNELS as input).
"""

import os

from pipeline.simulation.simulate import sweep_points


SWEEP_POINTS = sweep_points(config["sweep"])
#: the run of rule `kernels`: every rule that simulates takes it as input (cluster.smk's, figures_aggregation)
KERNELS = f"{RESULTS}/kernels/run.json"
#: Snakemake priority of the rules on the run's longest chain (kernels, a cluster scene's track and sweep) and
#: of figures_aggregation: started before the many short scene jobs, they no longer end a fresh clone's run
CHAIN_PRIORITY = 10


wildcard_constraints:
    point=one_of(SWEEP_POINTS),


localrules:
    sweep_collect,


rule kernels:
    # a 30-berry run that compiles the N-body kernels into numba's cache (one folder per version of their
    # sources, shared by every job: pipeline/kernel_cache.py) before any job that simulates starts: jobs started together each compiled them (about
    # 25 s of CPU each, 100 s of wall time on a busy machine) before the first had written the cache
    priority: CHAIN_PRIORITY
    conda:
        "../envs/cranberry.yaml"
    output:
        KERNELS,
    params:
        out=lambda w, output: os.path.dirname(output[0]),
    log:
        f"{RESULTS}/logs/kernels.log",
    benchmark:
        f"{RESULTS}/bench/rules/kernels.tsv"
    shell:
        "cranberry simulate --n 30 --boom-radius 8 --boom-final 7 --shrink-time 1 --t-end 1 --save-every 0.5"
        " --threads 1 --no-progress --out {params.out:q} > {log:q} 2>&1"


rule sweep_point:
    conda:
        "../envs/cranberry.yaml"
    input:
        kernels=KERNELS,
    output:
        json=f"{RESULTS}/sweeps/{{point}}/run.json",
        final=f"{RESULTS}/sweeps/{{point}}/final.csv",
    params:
        args=lambda w: SWEEP_POINTS[w.point],
        out=lambda w, output: os.path.dirname(output.json),
    threads: config["sweep"]["threads"]
    log:
        f"{RESULTS}/logs/sweeps/{{point}}.log",
    benchmark:
        f"{RESULTS}/bench/rules/sweeps/{{point}}.tsv"
    shell:
        "cranberry simulate {params.args} --threads {threads} --out {params.out:q} --quiet > {log:q} 2>&1"


rule sweep_collect:
    conda:
        "../envs/cranberry.yaml"
    input:
        expand(f"{RESULTS}/sweeps/{{point}}/run.json", point=SWEEP_POINTS),
    output:
        f"{RESULTS}/sweeps/sweep.csv",
    log:
        f"{RESULTS}/logs/sweeps/collect.log",
    benchmark:
        f"{RESULTS}/bench/rules/sweeps/collect.tsv"
    shell:
        "cranberry simulate --collect {input:q} --out {output:q} > {log:q} 2>&1"
