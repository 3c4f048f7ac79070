"""Reading the YAML files users write (scene.yaml, tolerances): safe, strict and bounded.

A safe loader (no Python objects) that also refuses what can only be a
mistake or an attack: a key given twice in one mapping (the last would
silently win), and aliases (``*name``: a few hundred bytes of nested aliases
expand to gigabytes, the "billion laughs"). Numbers follow YAML 1.2, so
``2e3`` is the float 2000 (PyYAML's YAML 1.1 reads it as a string).
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import yaml

from pipeline.core.errors import CranberryError

#: longest text of a user's value echoed in an error message
SHOW_CHARS = 60
#: largest scene.yaml read (bytes)
SCENE_YAML_BYTES = 64 * 1024


class StrictLoader(yaml.SafeLoader):
    """yaml.SafeLoader refusing duplicate keys and aliases, with YAML 1.2 floats."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.composer.ComposerError(None, None, "aliases (*name) are not accepted", event.start_mark)
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if isinstance(key, (str, int, float, bool)) or key is None:
                if key in seen:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {show(key)}", key_node.start_mark
                    )
                seen.add(key)
        return super().construct_mapping(node, deep=deep)


StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, StrictLoader.construct_mapping)
# YAML 1.2 core-schema floats with an exponent (1e3, 1.5E1, -2e-4); PyYAML's 1.1 rule needs a dot and a signed one
StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+.0123456789"),
)


def cut(text: str) -> str:
    """``text`` cut to SHOW_CHARS characters (ending in '...' when cut), for error messages."""
    return text if len(text) <= SHOW_CHARS else text[: SHOW_CHARS - 3] + "..."


def show(value: Any) -> str:
    """repr(value) cut to SHOW_CHARS characters, for error messages."""
    return cut(repr(value))


def read_yaml(path: Path, what: str, max_bytes: int) -> Any:
    """The content of the YAML file ``path`` (``what`` names it in errors), at most ``max_bytes`` long.

    Every failure (missing, too large, not UTF-8, invalid YAML, an alias, a
    duplicate key, deep nesting) is a one-line :class:`CranberryError`.
    """
    return parse_yaml(read_text(path, what, max_bytes), path, what)


def read_text(path: Path, what: str, max_bytes: int) -> str:
    """The UTF-8 text of the file ``path`` (``what`` names it in errors), at most ``max_bytes`` long."""
    path = Path(path)
    if not path.is_file():
        raise CranberryError(f"no {what}", path)
    if path.stat().st_size > max_bytes:
        raise CranberryError(f"{what} is larger than {max_bytes} bytes", path)
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise CranberryError(f"unreadable {what} ({exc.strerror})", path) from exc
    except UnicodeDecodeError as exc:
        raise CranberryError(f"{what} is not UTF-8 text", path) from exc


def parse_yaml(text: str, path: Path, what: str) -> Any:
    """The content of the YAML ``text`` that is (or will be) the file ``path``; errors as :func:`read_yaml`'s."""
    try:
        return yaml.load(text, Loader=StrictLoader)  # noqa: S506 (a SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise CranberryError(f"invalid YAML{where}: {getattr(exc, 'problem', None) or exc}", path) from exc
    except (ValueError, TypeError, RecursionError) as exc:  # a tagged value its constructor refuses; deep nesting
        raise CranberryError(f"invalid YAML: {type(exc).__name__}: {show(str(exc))}", path) from exc


def number(where: str, value: Any, path: Path, what: str = "") -> float:
    """``value`` of the key ``where`` as a float (an int too large for one is inf); a one-line error naming
    ``path`` (``what``: a prefix such as "lens file: ") when it is not an int or a float (a bool, a string)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise CranberryError(f"{what}'{where}' must be a number, got {show(value)}", path)
    try:
        return float(value)
    except OverflowError:
        return math.inf
