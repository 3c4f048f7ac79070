"""The cranberry-bog lab pipeline: media -> detections -> measurement -> fit -> report.

Every stage is reachable from the ``cranberry`` command (``pipeline.cli``);
the Snakefile only wires those commands together.
"""

from pipeline.kernel_cache import use_source_keyed_cache

use_source_keyed_cache()  # before anything imports numba (pipeline/kernel_cache.py)
