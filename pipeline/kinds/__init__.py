"""The scene kinds, one package each: the one place the CLI, Snakefile and report dispatch on ``kind``.

Each ``pipeline/kinds/<kind>/`` holds that kind's detect, measure, fit,
figures and synth modules and declares its registry entry ``KIND``
(:class:`pipeline.core.kind.Kind`) in its ``__init__``; a new kind is one new
folder plus its line here. Importing this registry imports no stage module.
Kinds never import each other; what they share lives in :mod:`pipeline._shared`.
"""

from __future__ import annotations

from pipeline.core.errors import CranberryError
from pipeline.core.kind import Kind
from pipeline.kinds import cluster, pile, rise
from pipeline.kinds import float as float_

#: kind name -> registry entry, in the order scenes are listed
KINDS: dict[str, Kind] = {k.KIND.name: k.KIND for k in (rise, pile, float_, cluster)}


def get_kind(name: str, where=None) -> Kind:
    """The registry entry of ``name``, or a one-line error for a kind not yet supported."""
    try:
        return KINDS[name]
    except KeyError:
        raise CranberryError(
            f"scene kind {name!r} is not supported yet (supported: {', '.join(KINDS)})", where
        ) from None
