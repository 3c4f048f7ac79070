"""Set scene.yaml's calibration keys in its text, keeping the user's comments, key order and layout.

A ruamel.yaml round trip: only the keys set here change. A mapping or list
already there is updated in place, so the comments on its lines and its
block or flow style stay; a new key is written in flow style
(``roi: [x0, y0, x1, y1]``). ``reference`` takes the place (and the comment)
of a ``px_per_m`` it replaces, as the two cannot both be given, and removes
that scale's ``px_per_m_err``.
"""

from __future__ import annotations

import io
from typing import Any

from ruamel.yaml import YAML
from ruamel.yaml.comments import CommentedMap, CommentedSeq
from ruamel.yaml.error import YAMLError

#: keys :func:`updated_text` sets or removes
CALIBRATION_KEYS = ("reference", "roi", "waterline")


def _yaml() -> YAML:
    y = YAML()  # round trip
    y.preserve_quotes = True
    y.width = 4096  # never fold a line the user wrote on one
    return y


def _flow(value: Any) -> Any:
    """``value`` (nested dicts and lists) as ruamel nodes in flow style."""
    if isinstance(value, dict):
        node = CommentedMap((k, _flow(v)) for k, v in value.items())
    elif isinstance(value, (list, tuple)):
        node = CommentedSeq(_flow(v) for v in value)
    else:
        return value
    node.fa.set_flow_style()
    return node


def _merge(old: Any, new: Any) -> Any:
    """``new`` written into ``old`` where both are mappings or lists (comments and style kept), else ``new``."""
    if isinstance(old, CommentedMap) and isinstance(new, dict):
        for key in [k for k in old if k not in new]:
            del old[key]
        for key, value in new.items():
            old[key] = _merge(old[key], value) if key in old else _flow(value)
        return old
    if isinstance(old, CommentedSeq) and isinstance(new, (list, tuple)) and len(old) == len(new):
        for i, value in enumerate(new):
            old[i] = _merge(old[i], value)
        return old
    return _flow(new)


def updated_text(text: str, values: dict[str, Any]) -> str:
    """``text`` (a scene.yaml mapping) with each key of ``values`` (one of CALIBRATION_KEYS) set, or removed
    where its value is None.

    Raises ValueError when ``text`` is not a YAML mapping ruamel can read.
    """
    y = _yaml()
    try:
        data = y.load(text) if text.strip() else CommentedMap()
    except YAMLError as exc:
        raise ValueError(f"scene.yaml is not YAML ruamel.yaml can edit ({' '.join(str(exc).split())})") from exc
    if not isinstance(data, CommentedMap):
        raise ValueError("scene.yaml is not a mapping of keys to values")
    for key, value in values.items():
        if key not in CALIBRATION_KEYS:
            raise ValueError(f"not a calibration key: {key!r}")
        if value is None:
            data.pop(key, None)
        elif key in data:
            data[key] = _merge(data[key], value)
        elif key == "reference" and "px_per_m" in data:
            pos = list(data).index("px_per_m")
            comment = data.ca.items.pop("px_per_m", None)
            del data["px_per_m"]
            data.pop("px_per_m_err", None)
            data.insert(pos, key, _flow(value))
            if comment is not None:
                data.ca.items[key] = comment
        else:
            data[key] = _flow(value)
    out = io.StringIO()
    y.dump(data, out)
    return out.getvalue()
