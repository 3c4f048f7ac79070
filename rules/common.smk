"""Shared by the Snakefile and rules/*.smk: scene discovery, the cluster sweep's points and input functions."""

import os
import re
import sys
from pathlib import Path

from pipeline.core.errors import CranberryError
from pipeline.core.scenefiles import scene_files
from pipeline.core.section import folder_name_problem, has_braces, named_file_problem
from pipeline.core.yamlio import SCENE_YAML_BYTES, read_yaml
from pipeline.simulation.figures import FIGURE_FILES
from pipeline.kinds import KINDS
from pipeline.kinds.cluster import SIM_DIR, SWEEP_DIR
from pipeline.simulation.simulate import point_folder


SCENES_DIR = config["scenes_dir"]
RESULTS = config["results_dir"]
ENV = "envs/cranberry.yaml"
AGGREGATION_FIGURES = [f"{RESULTS}/figures/{f}" for f in FIGURE_FILES]


def discover_scenes(root):
    """Scene name -> kind for every root/*/scene.yaml (None when unreadable or not a name).

    Read with the pipeline's strict loader (no aliases: a YAML bomb cannot hang the parse). A kind that is
    not one string (``kind: [rise]``) is None, so one bad scene.yaml never stops the workflow's parse.
    """
    scenes = {}
    for path in sorted(Path(root).glob("*/scene.yaml")):
        try:
            data = read_yaml(path, "scene.yaml", SCENE_YAML_BYTES)
        except CranberryError:
            data = None
        kind = data.get("kind") if isinstance(data, dict) else None
        scenes[path.parent.name] = kind if isinstance(kind, str) else None
    return scenes


def left_out(scenes):
    """The scenes the workflow cannot run, with why: a folder name Snakemake refuses, braces in the name of the
    media or lens file, or an unknown or unreadable kind."""
    out = {}
    for name, kind in scenes.items():
        why = folder_name_problem(name) or named_file_problem(Path(SCENES_DIR) / name)
        if why:
            out[name] = why
        elif kind not in KINDS:
            out[name] = (f"kind {kind!r} is not one of {', '.join(KINDS)}" if kind else "no readable 'kind'")
    return out


SCENES = discover_scenes(SCENES_DIR)
LEFT_OUT = left_out(SCENES)
for _name, _why in LEFT_OUT.items():
    print(f"cranberry-bog: {SCENES_DIR}/{_name} left out: {_why} (`cranberry analyze` on it says more)",
          file=sys.stderr)
KNOWN = {name: kind for name, kind in SCENES.items() if name not in LEFT_OUT}


def one_of(names):
    """A wildcard constraint matching exactly the given names (none: a pattern that matches nothing)."""
    return "|".join(re.escape(name) for name in names) or "(?!)"


wildcard_constraints:
    scene=one_of(KNOWN),


def scene_inputs(wildcards):
    """The scene folder's scene.yaml and every file beside it (media, truth), and the lens file its `camera` names;
    not a file whose name has braces (Snakemake would read them as wildcards and stop the workflow: a student's
    `notes{1}.txt` beside the media), which the analysis does not read (left_out refuses a braced media)."""
    return [str(p) for p in scene_files(Path(SCENES_DIR) / wildcards.scene) if not has_braces(p.name)]


def measurements(kind=None):
    return [f"{RESULTS}/{name}/measurement.json" for name, k in KNOWN.items() if kind in (None, k)]


def figure_targets():
    return [f"{RESULTS}/figures/{f}" for kind in sorted(set(KNOWN.values())) for f in KINDS[kind].figure_files]


#: the cluster scenes' model sweep (rules/cluster.smk): point folder name (e.g. A0.5335_Bo3) -> (A, Bo)
_GRID = config["cluster"]["sweep"]
CLUSTER_POINTS = {point_folder(a, b): (a, b) for a in _GRID["A"] for b in _GRID["bond"]}
if len(CLUSTER_POINTS) < len(_GRID["A"]) * len(_GRID["bond"]):
    raise ValueError(f"config cluster: sweep: two (A, bond) points share a folder name ({', '.join(CLUSTER_POINTS)})")
#: the grid's rows, one `cluster_simulate` job each: wildcard value (A as in the folder names) -> A
CLUSTER_ROWS = {f"{a:g}": a for a in _GRID["A"]}


def row_files(name):
    """The file ``name`` of every point of the row ``{crow}`` (A) of the grid: A<crow>_Bo<bond>/name (point_folder)."""
    return [f"{RESULTS}/{{scene}}/{SWEEP_DIR}/A{{crow}}_Bo{b:g}/{name}" for b in _GRID["bond"]]

def kind_extras(wildcards):
    """What `analyze` reads beyond the detections, by kind (cluster: the sweep's table and its points' trajectories)."""
    if "cluster_sweep" not in KINDS[KNOWN[wildcards.scene]].rules:
        return []
    sweep = f"{RESULTS}/{wildcards.scene}/{SWEEP_DIR}"
    return [f"{sweep}/sweep.csv", *(f"{sweep}/{p}/trajectory.npz" for p in CLUSTER_POINTS)]


def aggregation_figures():
    """The paper's simulation figures, in the default run only when a cluster scene is there."""
    return AGGREGATION_FIGURES if "cluster" in KNOWN.values() else []
