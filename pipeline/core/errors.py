"""The one error type users see.

A :class:`CranberryError` carries a single-line message that names the file
(or argument) at fault and what is wrong; the CLI prints it on stderr and
exits non-zero.
"""

from __future__ import annotations

from pathlib import Path


class CranberryError(Exception):
    """A user-facing failure with a one-line message."""

    def __init__(self, message: str, path: str | Path | None = None):
        message = " ".join(str(message).split())  # always one line
        if path is not None:
            message = f"{path}: {message}"
        super().__init__(message)
