"""Shared by the Snakefile and rules/*.smk: scene discovery and input functions."""

import os
import re
from pathlib import Path

import yaml

from pipeline.simulation.figures import FIGURE_FILES
from pipeline.kinds import KINDS


SCENES_DIR = config["scenes_dir"]
RESULTS = config["results_dir"]
ENV = "envs/cranberry.yaml"
AGGREGATION_FIGURES = [f"{RESULTS}/figures/{f}" for f in FIGURE_FILES]


def discover_scenes(root):
    """Scene name -> kind for every root/*/scene.yaml (kind None when unreadable)."""
    scenes = {}
    for path in sorted(Path(root).glob("*/scene.yaml")):
        try:
            kind = (yaml.safe_load(path.read_text()) or {}).get("kind")
        except (OSError, yaml.YAMLError, AttributeError):
            kind = None
        scenes[path.parent.name] = kind
    return scenes


SCENES = discover_scenes(SCENES_DIR)
KNOWN = {name: kind for name, kind in SCENES.items() if kind in KINDS}


wildcard_constraints:
    scene="|".join(re.escape(name) for name in KNOWN) or "no-scenes",


def scene_inputs(wildcards):
    """The scene folder's scene.yaml and every file beside it (media, truth)."""
    folder = Path(SCENES_DIR) / wildcards.scene
    return sorted(str(p) for p in folder.iterdir() if p.is_file())


def measurements(kind=None):
    return [f"{RESULTS}/{name}/measurement.json" for name, k in KNOWN.items() if kind in (None, k)]


def figure_targets():
    return [f"{RESULTS}/figures/{f}" for kind in sorted(set(KNOWN.values())) for f in KINDS[kind].figure_files]


def kind_extras(wildcards):
    """What `analyze` needs beyond the detections, by kind (cluster: the model sweep)."""
    rules = KINDS[KNOWN[wildcards.scene]].rules
    return [f"{RESULTS}/{wildcards.scene}/sweep/sweep.csv"] if "cluster_sweep" in rules else []




def aggregation_figures():
    """The paper's simulation figures, in the default run only when a cluster scene is there."""
    return AGGREGATION_FIGURES if "cluster" in KNOWN.values() else []
