"""cranberry-bog: every scene in videos/ tracked, measured and fitted; one summary.

Each rule is a thin `shell:` call of the `cranberry` CLI, with a log and a
benchmark. Scenes are discovered from videos/*/scene.yaml; the kind registry
(pipeline/kinds/) says which rules a kind needs, so a scene's DAG holds
only those (`snakemake -n` shows it). The settings (config/config.yaml and
config/sweep.yaml) are validated against config/schema.yaml, which documents
them. Parsing imports only the light kind registry: no stage module.
"""

import subprocess
import sys

from snakemake.utils import validate


configfile: "config/config.yaml"
configfile: "config/sweep.yaml"


validate(config, "config/schema.yaml")


include: "rules/common.smk"


# cheap steps: on a cluster they run beside Snakemake, not as batch jobs (also figures_<kind>, cluster_sweep,
# sweep_collect, in their rules)
localrules:
    summary,
    report,


onsuccess:
    # every scene the workflow could run is measured, but a scene it left out (an unknown or unreadable kind,
    # braces in the folder name) leaves the section incomplete: the report lists it with why; say so at the
    # end too and exit 1, as for a failed scene (not for other targets, e.g. `snakemake sweep`)
    if LEFT_OUT and "all" in (getattr(getattr(workflow, "dag_settings", None), "targets", None) or {"all"}):
        print(
            f"cranberry-bog: {len(LEFT_OUT)} scene(s) of {SCENES_DIR} left out, listed in the report: "
            + "; ".join(f"{name}: {why}" for name, why in LEFT_OUT.items()),
            file=sys.stderr,
        )
        sys.exit(1)


onerror:
    # a scene failed (Snakemake's --keep-going ran the others): rebuild the summary and the report from what
    # was measured and name every scene without a measurement, with its one-line reason and log
    subprocess.run(["cranberry", "section", "--results", RESULTS, "--scenes", SCENES_DIR])


rule all:
    input:
        f"{RESULTS}/summary.csv",
        figure_targets(),
        aggregation_figures(),
        f"{RESULTS}/report.html",


rule paper_figures:
    # every figure of the paper the project regenerates, whatever scenes there are
    input:
        [f"{RESULTS}/figures/{f}" for kind in KINDS.values() for f in kind.figure_files],
        AGGREGATION_FIGURES,


rule sweep:
    # not part of `all`: `snakemake sweep --cores all` runs config/sweep.yaml's parameter sweep
    input:
        f"{RESULTS}/sweeps/sweep.csv",


include: "rules/simulate.smk"
include: "rules/cluster.smk"


rule track:
    # the kinds whose entry lists `track`: all but cluster (track_cluster, below). A rise scene's track also
    # writes annotated_frames.mkv (the frames of annotated.mp4, so that analyze does not decode the video
    # again); not an output here: a media whose frame count is unknown keeps none, and analyze then decodes
    wildcard_constraints:
        scene=one_of(name for name, kind in KNOWN.items() if "track" in KINDS[kind].rules),
    conda:
        ENV
    input:
        scene_inputs,
    output:
        csv=f"{RESULTS}/{{scene}}/detections.csv",
        meta=f"{RESULTS}/{{scene}}/detections.json",
    params:
        folder=lambda w: f"{SCENES_DIR}/{w.scene}",
        out=lambda w: f"{RESULTS}/{w.scene}",
    log:
        f"{RESULTS}/logs/track/{{scene}}.log",
    benchmark:
        f"{RESULTS}/bench/rules/track/{{scene}}.tsv"
    shell:
        "cranberry track {params.folder:q} --out {params.out:q} --quiet > {log:q} 2>&1"


use rule track as track_cluster with:
    # cluster scenes: `track` with the model sweep's start as extra outputs (rules/cluster.smk); the chain
    # kernels -> track_cluster -> cluster_simulate -> analyze is the run's longest: its rules start first
    priority: CHAIN_PRIORITY
    wildcard_constraints:
        scene=one_of(name for name, kind in KNOWN.items() if "track_cluster" in KINDS[kind].rules),
    output:
        csv=f"{RESULTS}/{{scene}}/detections.csv",
        meta=f"{RESULTS}/{{scene}}/detections.json",
        init=f"{RESULTS}/{{scene}}/{SIM_DIR}/init.csv",
        options=f"{RESULTS}/{{scene}}/{SIM_DIR}/args.txt",


rule analyze:
    conda:
        ENV
    input:
        scene=scene_inputs,
        detections=f"{RESULTS}/{{scene}}/detections.csv",
        extras=kind_extras,
    output:
        f"{RESULTS}/{{scene}}/measurement.json",
    params:
        folder=lambda w: f"{SCENES_DIR}/{w.scene}",
        out=lambda w: f"{RESULTS}/{w.scene}",
    log:
        f"{RESULTS}/logs/analyze/{{scene}}.log",
    benchmark:
        f"{RESULTS}/bench/rules/analyze/{{scene}}.tsv"
    shell:
        "cranberry analyze {params.folder:q} --out {params.out:q} --detections {input.detections:q}"
        " --quiet > {log:q} 2>&1"


rule summary:
    conda:
        ENV
    input:
        measurements(),
    output:
        f"{RESULTS}/summary.csv",
    params:
        scenes=SCENES_DIR,
    log:
        f"{RESULTS}/logs/summary.log",
    benchmark:
        f"{RESULTS}/bench/rules/summary.tsv"
    shell:
        "cranberry summary {input:q} --scenes {params.scenes:q} --out {output:q} > {log:q} 2>&1"


for _kind in sorted(KINDS):

    rule:
        name:
            f"figures_{_kind}"
        localrule: True
        conda:
            ENV
        input:
            measurements(_kind),
        output:
            [f"{RESULTS}/figures/{f}" for f in KINDS[_kind].figure_files],
        params:
            kind=_kind,
            out=lambda w, output: os.path.dirname(output[0]),
            scenes=SCENES_DIR,
        log:
            f"{RESULTS}/logs/figures/{_kind}.log",
        benchmark:
            f"{RESULTS}/bench/rules/figures_{_kind}.tsv"
        shell:
            "cranberry figures {params.kind} --out {params.out:q} --scenes {params.scenes:q} --measurements {input:q} > {log:q} 2>&1"


rule report:
    conda:
        ENV
    input:
        summary=f"{RESULTS}/summary.csv",
        figures=figure_targets(),
        paper_figures=aggregation_figures(),
        measurements=measurements(),
    output:
        f"{RESULTS}/report.html",
    params:
        results=lambda w, output: os.path.dirname(output[0]),
        scenes=SCENES_DIR,
    log:
        f"{RESULTS}/logs/report.log",
    benchmark:
        f"{RESULTS}/bench/rules/report.tsv"
    shell:
        "cranberry report --results {params.results:q} --scenes {params.scenes:q} --out {output:q} > {log:q} 2>&1"


rule figures_aggregation:
    # the paper's Fig. 4(c), 5(a), 5(b) and its movie, from the simulator alone (after the kernels: started
    # early, so that its ~15 s do not end the run)
    priority: CHAIN_PRIORITY
    conda:
        ENV
    input:
        kernels=KERNELS,
    output:
        AGGREGATION_FIGURES,
    params:
        out=lambda w, output: os.path.dirname(output[0]),
    log:
        f"{RESULTS}/logs/figures/aggregation.log",
    benchmark:
        f"{RESULTS}/bench/rules/figures_aggregation.tsv"
    shell:
        "cranberry figures aggregation --out {params.out:q} > {log:q} 2>&1"
