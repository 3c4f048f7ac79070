"""Reading a JSON object the project or a user wrote (a measurement, a practice set's hidden files).

One reader, so that every such file fails alike: a one-line :class:`~pipeline.core.errors.CranberryError`
naming it when it is not a regular file (a folder, a device, a pipe: not opened, which could block or never
end), larger than a bound, unreadable, not valid JSON (a truncated copy) or not a JSON object.
"""

from __future__ import annotations

import json
from pathlib import Path

from pipeline.core.errors import CranberryError
from pipeline.core.yamlio import cut

#: the largest JSON file read (a cluster measurement.json, with its g(r) and series, is well under 1 MB)
MAX_JSON_BYTES = 64 * 2**20


def read_json_object(path: str | Path, what: str = "the file") -> dict:
    """The JSON object in ``path``; ``what`` names the file in the error when it holds another JSON value."""
    path = Path(path)
    try:
        if not path.is_file():
            raise CranberryError("not a regular file (a folder or a device?)", path)
        with open(path, "rb") as f:  # bounded: a huge file named here is not read whole
            data = f.read(MAX_JSON_BYTES + 1)
    except OSError as exc:
        raise CranberryError(f"unreadable ({exc})", path) from exc
    if len(data) > MAX_JSON_BYTES:
        raise CranberryError(f"larger than {MAX_JSON_BYTES // 2**20} MB: not {what}", path)
    try:
        value = json.loads(data)
    except ValueError as exc:  # UnicodeDecodeError included
        raise CranberryError(f"not valid JSON ({exc})", path) from exc
    if not isinstance(value, dict):
        raise CranberryError(f"{what} must be a JSON object, got {cut(json.dumps(value))}", path)
    return value
