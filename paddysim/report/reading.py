"""JSON files of report folders, read and checked (an InputError names the file)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from perception.errors import InputError
from perception.yamlio import read_text_checked

MAX_BYTES = 256 << 20  # 256 MiB: a detection-area map of many thousand cells fits


def read_json(path: Path, what: str) -> dict[str, Any]:
    """``path`` parsed: a JSON object (``what`` names the file's kind in messages)."""
    text = read_text_checked(path, what, MAX_BYTES)
    try:
        data = json.loads(text)
    except ValueError as err:
        raise InputError(f"{path}: not valid JSON ({str(err).splitlines()[0]}).") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: a {what} is a JSON object, not a {type(data).__name__}.")
    return data
