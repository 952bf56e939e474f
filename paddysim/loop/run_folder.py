"""A closed-loop run folder, read and checked: the one reader of ``report.json``,
``gt.jsonl``, ``scenario.yaml``, ``det.txt`` and ``tracks.txt`` as a run wrote them.

``paddysim run … --replay`` (:mod:`paddysim.loop.replay`) and ``paddysim pem fit``
(:mod:`paddysim.pem.runs`) both read run folders through :class:`RunFolder`. Each file is
read when first asked for and checked whole: encoding (UTF-8), size, JSON or YAML syntax,
every field's type and range; frames are integers from 1 to
:data:`perception.mot_io.MAX_FRAME`, ids integers (never floats). Every problem is an
:class:`perception.errors.InputError` naming the file, the line where there is one and the
field.

``gt.jsonl`` holds one JSON object a line, the fields of
:class:`paddysim.sensors.groundtruth.GroundTruth`: ``frame`` (int, from 1), ``actor_id``
(int >= 0), ``class_name`` (``person`` or ``water_buffalo``), ``visible_box`` and
``amodal_box`` (null or ``[x1, y1, x2, y2]`` px with x2 >= x1, y2 >= y1), ``visibility`` and
``truncation`` (0 to 1), ``visible_pixels`` (int >= 0), ``distance`` (m, >= 0),
``ground_xy`` and ``velocity`` (null or two numbers: m, m/s) and ``posture`` (str).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from paddysim.scenario import Scenario, load_scenario
from paddysim.sensors.groundtruth import GroundTruth
from perception import CLASS_NAMES
from perception.errors import InputError
from perception.mot_io import MAX_FRAME, MAX_ID, MotRows, read_detections, read_tracks
from perception.yamlio import read_text_checked, read_yaml

REPORT_MAX_BYTES = 64 << 20  # 64 MiB
GT_MAX_BYTES = 1 << 30  # 1 GiB
GT_FIELDS = tuple(GroundTruth.__dataclass_fields__)
"""Every field of a ``gt.jsonl`` record, in the order the runs write them."""


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) \
        and math.isfinite(value)


def _integer(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _box(value: Any) -> str | None:
    if value is None:
        return None
    if not isinstance(value, list) or len(value) != 4 or not all(map(_number, value)):
        return "null or [x1, y1, x2, y2], four finite numbers of pixels"
    if value[2] < value[0] or value[3] < value[1]:
        return "a box with x2 >= x1 and y2 >= y1"
    return None


def _pair(value: Any) -> str | None:
    if value is None or (isinstance(value, list) and len(value) == 2
                         and all(map(_number, value))):
        return None
    return "null or two finite numbers"


def _fraction(value: Any) -> str | None:
    return None if _number(value) and 0 <= value <= 1 else "a number from 0 to 1"


_CHECKS = {
    "frame": lambda v: None if _integer(v) and 1 <= v <= MAX_FRAME else
    f"an integer frame number from 1 to {MAX_FRAME}",
    "actor_id": lambda v: None if _integer(v) and 0 <= v <= MAX_ID else
    "an integer id from 0 to 2^63 - 1",
    "class_name": lambda v: None if isinstance(v, str) and v in CLASS_NAMES else
    f"one of {', '.join(CLASS_NAMES)}",
    "visible_box": _box,
    "amodal_box": _box,
    "visibility": _fraction,
    "truncation": _fraction,
    "visible_pixels": lambda v: None if _integer(v) and v >= 0 else "an integer >= 0",
    "distance": lambda v: None if _number(v) and v >= 0 else "a finite number of metres >= 0",
    "ground_xy": _pair,
    "velocity": _pair,
    "posture": lambda v: None if isinstance(v, str) else "a string",
}


def _json(path: Path, text: str, line: int | None = None) -> Any:
    where = f"{path}, line {line}" if line is not None else str(path)
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        at = f"line {err.lineno} column {err.colno}" if line is None else f"column {err.colno}"
        raise InputError(f"{where}: not valid JSON ({err.msg} at {at}).") from None
    except RecursionError:
        raise InputError(f"{where}: not valid here: JSON nested too deeply.") from None
    except ValueError as err:  # an integer of more digits than int() converts
        raise InputError(f"{where}: not valid JSON ({str(err).splitlines()[0]}).") from None


def read_report(path: str | Path) -> dict:
    """``report.json`` parsed and checked: a JSON object whose ``frames`` is an integer from
    1 to :data:`perception.mot_io.MAX_FRAME` (other fields are checked where used)."""
    path = Path(path)
    report = _json(path, read_text_checked(path, "run report", REPORT_MAX_BYTES))
    if not isinstance(report, dict):
        raise InputError(f"{path}: a run report is a JSON object, not a "
                         f"{type(report).__name__}.")
    if "frames" not in report:
        raise InputError(f"{path}: field 'frames' is missing; a run report counts its frames.")
    frames = report["frames"]
    if not _integer(frames) or not 1 <= frames <= MAX_FRAME:
        raise InputError(f"{path}: field 'frames' is {frames!r:.60}; expected a whole number "
                         f"from 1 to {MAX_FRAME}.")
    return report


def read_ground_truth(path: str | Path, frames: int | None = None,
                      required: tuple[str, ...] = GT_FIELDS) -> dict[int, list[dict]]:
    """``gt.jsonl`` → frame → its records (parsed JSON objects, file order), each checked.

    Args:
        path: the file.
        frames: the run's frame count (a record past it is refused); None: no bound but
            :data:`perception.mot_io.MAX_FRAME`.
        required: the fields each record must hold (the others may be absent; a field not
            in :data:`GT_FIELDS` is refused).
    """
    path = Path(path)
    text = read_text_checked(path, "ground-truth", GT_MAX_BYTES)
    out: dict[int, list[dict]] = {}
    seen: dict[tuple[int, int], int] = {}
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        rec = _json(path, line, number)
        if not isinstance(rec, dict):
            raise InputError(f"{path}, line {number}: a ground-truth record is a JSON "
                             f"object, not a {type(rec).__name__}.")
        for key in rec:
            if key not in _CHECKS:
                raise InputError(f"{path}, line {number}: field {key!r:.60} is not a "
                                 f"ground-truth field (known: {', '.join(GT_FIELDS)}).")
        for key in required:
            if key not in rec:
                raise InputError(f"{path}, line {number}: field {key!r} is missing.")
        for key, value in rec.items():
            want = _CHECKS[key](value)
            if want is not None:
                raise InputError(f"{path}, line {number}: field {key!r} is {value!r:.80}; "
                                 f"expected {want}.")
        frame = rec["frame"]
        if frames is not None and frame > frames:
            raise InputError(f"{path}, line {number}: field 'frame' is {frame}; the run has "
                             f"frames 1 to {frames} (report.json).")
        if "actor_id" in rec:
            first = seen.setdefault((frame, rec["actor_id"]), number)
            if first != number:
                raise InputError(f"{path}, line {number}: field 'actor_id': actor "
                                 f"{rec['actor_id']} occurs twice in frame {frame} (also on "
                                 f"line {first}).")
        out.setdefault(frame, []).append(rec)
    return out


class RunFolder:
    """A run folder: its files read (and checked) on first use.

    Args:
        path: the folder.
        flag: how the messages name it (``--replay DIR``, ``RUN_DIR``).
    """

    def __init__(self, path: str | Path, flag: str = "run folder") -> None:
        self.dir = Path(path)
        self.flag = flag
        if not self.dir.is_dir():
            raise InputError(f"{flag} {self.dir}: no such run folder")
        self._report: dict | None = None

    def require(self, names: tuple[str, ...], why: str) -> None:
        """InputError unless every file in ``names`` is there (``why`` says what needs them)."""
        missing = [n for n in names if not (self.dir / n).is_file()]
        if missing:
            raise InputError(f"{self.flag} {self.dir}: {why}; it lacks {', '.join(missing)}")

    def has(self, name: str) -> bool:
        return (self.dir / name).is_file()

    def report(self) -> dict:
        """``report.json``, checked (see :func:`read_report`)."""
        if self._report is None:
            self._report = read_report(self.dir / "report.json")
        return self._report

    @property
    def frames(self) -> int:
        """The run's frame count (report.json's ``frames``)."""
        return int(self.report()["frames"])

    def scenario(self) -> Scenario:
        """``scenario.yaml`` validated, named by its ``name`` field (else the folder's)."""
        path = self.dir / "scenario.yaml"
        scenario = load_scenario(str(path))
        raw, _ = read_yaml(path, "scenario")
        name = raw.get("name") if isinstance(raw, dict) else None
        if name is not None and not isinstance(name, str):
            raise InputError(f"{path}: field 'name' is {name!r:.60}; expected a string.")
        return Scenario(str(name or self.dir.name), path, scenario.data)

    def ground_truth(self, frames: int | None = None,
                     required: tuple[str, ...] = GT_FIELDS) -> dict[int, list[dict]]:
        """``gt.jsonl`` (see :func:`read_ground_truth`)."""
        return read_ground_truth(self.dir / "gt.jsonl", frames, required)

    def detections(self, frames: int | None = None) -> np.ndarray:
        """``det.txt`` with its features: ``(rows, 10 + D)`` float64, frames ascending
        (:func:`perception.mot_io.read_detections`); a frame past ``frames`` is refused."""
        path = self.dir / "det.txt"
        rows = read_detections(path)
        if frames is not None and len(rows) and int(rows[-1, 0]) > frames:
            raise InputError(f"{path}: frame {int(rows[-1, 0])} is past the run's {frames} "
                             "frames (report.json)")
        return rows

    def tracks(self) -> MotRows:
        """``tracks.txt`` (:func:`perception.mot_io.read_tracks`)."""
        return read_tracks(self.dir / "tracks.txt")
