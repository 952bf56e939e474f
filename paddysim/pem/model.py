"""A fitted perception error model, loaded from ``pem.json`` and checked.

Look-ups are plain dict and float work (the env calls them for every actor every step).
The detection probability of a (class, posture, range, visibility) cell is its hit share
when it has ``min_trials`` trials or more; otherwise the model backs off to the cell pooled
over postures, then over classes too, then to the range bin alone, then to the overall
share — so a sparse table still answers everywhere with the most specific data it has.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np

from paddysim.pem import bins
from paddysim.pem.fit import FORMAT, VERSION
from perception.errors import InputError

DEFAULT_FILE = Path(__file__).resolve().parents[2] / "assets" / "pem" / "pem.json"


def _need(data: dict, dotted: str, kind, source: str):
    node = data
    for key in dotted.split("."):
        if not isinstance(node, dict) or key not in node:
            raise InputError(f"{source}: field {dotted} is missing (not a pem.json written "
                             "by `paddysim pem fit`?)")
        node = node[key]
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if float in kinds:
        kinds = (*kinds, int)
    if isinstance(node, bool) or not isinstance(node, kinds):
        raise InputError(f"{source}: field {dotted} must be "
                         f"{' or '.join(k.__name__ for k in kinds)}, got {node!r:.60}")
    return node


class PerceptionErrorModel:
    """The model's parameters and look-ups (see :mod:`paddysim.pem.fit` for their meaning)."""

    def __init__(self, data: dict, source: str = "pem.json") -> None:
        self.data, self.source = data, source
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise InputError(f"{source}: field format must be {FORMAT!r} (not a pem.json "
                             "written by `paddysim pem fit`)")
        if data.get("version") != VERSION:
            raise InputError(f"{source}: field version {data.get('version')!r} is not "
                             f"{VERSION}")
        edges = _need(data, "bins.range_m", list, source)
        vis = _need(data, "bins.visibility", list, source)
        if list(map(float, edges)) != list(bins.RANGE_EDGES) or \
                list(map(float, vis)) != list(bins.VISIBILITY_EDGES):
            raise InputError(f"{source}: field bins differs from this paddysim's bins "
                             "(refit with `paddysim pem fit`)")
        self.min_trials = int(_need(data, "detection.min_trials", int, source))
        cells = _need(data, "detection.cells", list, source)
        full, no_posture, no_class, by_range = Counter(), Counter(), Counter(), Counter()
        full_n, no_posture_n, no_class_n, by_range_n = Counter(), Counter(), Counter(), Counter()
        total = [0, 0]
        for i, c in enumerate(cells):
            try:
                cls, posture = str(c["class"]), str(c["posture"])
                rb, vb, n, k = (int(c[key]) for key in ("range_bin", "visibility_bin",
                                                        "trials", "hits"))
            except (KeyError, TypeError, ValueError):
                raise InputError(f"{source}: field detection.cells[{i}] needs class, "
                                 "posture, range_bin, visibility_bin, trials, hits") from None
            if not (0 <= rb < len(edges) - 1 and 0 <= vb < len(vis) - 1 and 0 <= k <= n):
                raise InputError(f"{source}: field detection.cells[{i}] is out of range")
            for table, tn, key in ((full, full_n, (cls, posture, rb, vb)),
                                   (no_posture, no_posture_n, (cls, rb, vb)),
                                   (no_class, no_class_n, (rb, vb)),
                                   (by_range, by_range_n, rb)):
                table[key] += k
                tn[key] += n
            total[0] += k
            total[1] += n
        self._tables = ((full, full_n), (no_posture, no_posture_n), (no_class, no_class_n),
                        (by_range, by_range_n))
        self.overall = total[0] / total[1] if total[1] else 0.0
        self._cache: dict[tuple, float] = {}
        noise = _need(data, "box_noise", dict, source)
        for key in ("mean", "std", "rho"):
            v = _need(data, f"box_noise.{key}", list, source)
            if len(v) != 4:
                raise InputError(f"{source}: field box_noise.{key} must hold 4 numbers")
        self.noise_mean = [float(v) for v in noise["mean"]]
        self.noise_std = [float(v) for v in noise["std"]]
        self.noise_rho = [float(v) for v in noise["rho"]]
        tr = "tracking"
        delay_values = _need(data, f"{tr}.confirmation_delay_frames.values", list, source)
        delay_counts = _need(data, f"{tr}.confirmation_delay_frames.counts", list, source)
        if len(delay_values) != len(delay_counts):
            raise InputError(f"{source}: field {tr}.confirmation_delay_frames: values and "
                             "counts differ in length")
        self.delay_values = np.array(delay_values or [2], int)
        counts = np.array(delay_counts or [1], float)
        self.delay_p = counts / counts.sum()
        self.p_loss = float(_need(data, f"{tr}.loss_per_frame", float, source))
        self.p_coast = float(_need(data, f"{tr}.coast_prob", float, source))
        self.p_switch = float(_need(data, f"{tr}.id_switch_per_frame", float, source))
        self.max_age = int(_need(data, f"{tr}.max_age_frames", int, source))
        self.false_per_minute = float(_need(data, "false_tracks.per_minute", float, source))
        self.false_durations = np.array(_need(data, "false_tracks.duration_frames", list,
                                              source) or [1], int)
        boxes = _need(data, "false_tracks.boxes", list, source)
        try:
            self.false_boxes = np.array(boxes, float).reshape(-1, 4)
        except ValueError:
            raise InputError(f"{source}: field false_tracks.boxes must be [x1, y1, x2, y2] "
                             "rows") from None
        self.blind_zone_m = float(_need(data, "blind_zone.range_m", float, source))

    @classmethod
    def load(cls, path: str | Path | None = None) -> PerceptionErrorModel:
        """Read ``path`` (default: the shipped ``assets/pem/pem.json``)."""
        path = Path(path) if path is not None else DEFAULT_FILE
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except OSError as err:
            raise InputError(f"{path}: cannot read the perception error model ({err.strerror})"
                             ) from None
        except (json.JSONDecodeError, UnicodeDecodeError) as err:
            raise InputError(f"{path}: not JSON ({err})") from None
        return cls(data, str(path))

    def p_detect(self, class_name: str, posture: str, range_m: float,
                 visibility: float) -> float:
        """Probability (0..1) that the object is detected in a frame."""
        rb, vb = bins.range_bin(range_m), bins.visibility_bin(visibility)
        key = (class_name, posture, rb, vb)
        p = self._cache.get(key)
        if p is None:
            p = self.overall
            for (hits, trials), k in zip(self._tables, (key, key[0:1] + key[2:], key[2:],
                                                        rb), strict=True):
                n = trials.get(k, 0)
                if n >= self.min_trials:
                    p = hits[k] / n
                    break
            self._cache[key] = p
        return p

    def p_tracked_by_range(self) -> list[float | None]:
        """The fitted share of frames an object had a track, per range bin (None: no data)."""
        t = self.data.get("tracked", {})
        return [k / n if n else None for n, k in zip(t.get("trials", []), t.get("hits", []),
                                                     strict=False)]
