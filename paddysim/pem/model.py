"""A fitted perception error model, loaded from ``pem.json`` and checked.

Look-ups are plain dict and float work (the env calls them for every actor every step).
The detection probability of a (class, posture, range, visibility) cell is its hit share
when it has ``min_trials`` trials or more; otherwise the model backs off to the cell pooled
over postures, then over classes too, then to the range bin alone, then to the overall
share — so a sparse table still answers everywhere with the most specific data it has.

Versions: a version 2 file (``paddysim pem fit`` writes it) adds ``box_bias`` (edge biases
and spreads by class and range, :mod:`paddysim.pem.edges`) and ``miss_chain`` (correlated
misses, :mod:`paddysim.pem.chain`), and may add ``box_border`` (the box bottom of bodies
cut by the image's bottom edge, :mod:`paddysim.pem.border`). A version 1 file still loads
and samples exactly as
before (one box noise for all ranges, independent misses): ``version`` tells the sampler
which parts it has. Any other version is refused naming the versions this paddysim reads.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from pathlib import Path

import numpy as np

from paddysim.pem import bins
from paddysim.pem.border import BorderTable
from paddysim.pem.chain import persistence
from paddysim.pem.edges import EdgeTable, GeometryTable
from paddysim.pem.fit import FORMAT, VERSIONS
from perception.errors import InputError
from perception.yamlio import read_text_checked

# the default model: version 2, fitted and validated per policy on the shipped stack
DEFAULT_FILE = Path(__file__).resolve().parents[2] / "assets" / "pem" / "pem-v2.json"


MAX_BYTES = 64 << 20  # 64 MiB: the largest pem.json read


def _need(data: dict, dotted: str, kind, source: str):
    """The value at ``dotted``, which must be of ``kind`` (float admits int; numbers finite)."""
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
    if isinstance(node, float) and not math.isfinite(node):
        raise InputError(f"{source}: field {dotted} must be a finite number, got {node!r}")
    return node


def _is_int(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _number(data: dict, dotted: str, source: str, low: float | None = None,
            high: float | None = None, integer: bool = False) -> float | int:
    """A finite number (an int when ``integer``) at ``dotted`` within ``[low, high]``."""
    v = _need(data, dotted, int if integer else float, source)
    if (low is not None and v < low) or (high is not None and v > high):
        span = f"from {low} to {high}" if low is not None and high is not None else \
            (f">= {low}" if low is not None else f"<= {high}")
        raise InputError(f"{source}: field {dotted} is {v!r}; expected a number {span}")
    return v


def _numbers(data: dict, dotted: str, source: str, length: int | None = None,
             low: float | None = None, high: float | None = None,
             integer: bool = False) -> list:
    """A list of finite numbers (ints when ``integer``) at ``dotted``, each within
    ``[low, high]``, of ``length`` items when given."""
    values = _need(data, dotted, list, source)
    if length is not None and len(values) != length:
        raise InputError(f"{source}: field {dotted} must hold {length} numbers, got "
                         f"{len(values)}")
    ok = _is_int if integer else _is_number
    for i, v in enumerate(values):
        if not ok(v) or (low is not None and v < low) or (high is not None and v > high):
            kind = "an integer" if integer else "a finite number"
            span = "" if low is None else (f" from {low} to {high}" if high is not None
                                           else f" >= {low}")
            raise InputError(f"{source}: field {dotted}[{i}] is {v!r:.60}; expected {kind}"
                             f"{span}")
    return values


class PerceptionErrorModel:
    """The model's parameters and look-ups (see :mod:`paddysim.pem.fit` for their meaning).

    Every field the sampler and ``pem report`` read is checked here, so a bad file fails
    when it loads (InputError naming the field), never while an episode runs.
    """

    def __init__(self, data: dict, source: str = "pem.json") -> None:
        self.data, self.source = data, source
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise InputError(f"{source}: field format must be {FORMAT!r} (not a pem.json "
                             "written by `paddysim pem fit`)")
        version = data.get("version")
        if isinstance(version, bool) or version not in VERSIONS:
            raise InputError(f"{source}: field version {version!r:.60} is not one this "
                             f"paddysim reads ({', '.join(map(str, VERSIONS))}); refit with "
                             "`paddysim pem fit RUN_DIR… --out pem.json`")
        self.version = int(version)
        edges = _numbers(data, "bins.range_m", source)
        vis = _numbers(data, "bins.visibility", source)
        if list(map(float, edges)) != list(bins.RANGE_EDGES) or \
                list(map(float, vis)) != list(bins.VISIBILITY_EDGES):
            raise InputError(f"{source}: field bins differs from this paddysim's bins "
                             "(refit with `paddysim pem fit`)")
        self.min_trials = int(_number(data, "detection.min_trials", source, low=1,
                                      integer=True))
        cells = _need(data, "detection.cells", list, source)
        full, no_posture, no_class, by_range = Counter(), Counter(), Counter(), Counter()
        full_n, no_posture_n, no_class_n, by_range_n = Counter(), Counter(), Counter(), Counter()
        total = [0, 0]
        for i, c in enumerate(cells):
            keys = ("range_bin", "visibility_bin", "trials", "hits")
            if not isinstance(c, dict) or not all(k in c for k in ("class", "posture", *keys)) \
                    or not isinstance(c["class"], str) or not isinstance(c["posture"], str) \
                    or not all(_is_int(c[k]) for k in keys):
                raise InputError(f"{source}: field detection.cells[{i}] needs class and "
                                 "posture (strings), range_bin, visibility_bin, trials and "
                                 f"hits (integers); got {c!r:.80}")
            cls, posture = c["class"], c["posture"]
            rb, vb, n, k = (c[key] for key in keys)
            if not (0 <= rb < len(edges) - 1 and 0 <= vb < len(vis) - 1 and 0 <= k <= n):
                raise InputError(f"{source}: field detection.cells[{i}] is out of range (bins "
                                 f"0..{len(edges) - 2} and 0..{len(vis) - 2}, 0 <= hits <= "
                                 "trials)")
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
        if "tracked" in data:
            trials = _numbers(data, "tracked.trials", source, low=0, integer=True)
            hits = _numbers(data, "tracked.hits", source, len(trials), low=0, integer=True)
            if any(k > n for n, k in zip(trials, hits, strict=True)):
                raise InputError(f"{source}: field tracked.hits exceeds tracked.trials")
        _need(data, "box_noise", dict, source)
        self.noise_mean = [float(v) for v in _numbers(data, "box_noise.mean", source, 4)]
        self.noise_std = [float(v) for v in _numbers(data, "box_noise.std", source, 4, low=0)]
        self.noise_rho = [float(v) for v in _numbers(data, "box_noise.rho", source, 4, low=-1,
                                                     high=1)]
        tr = "tracking"
        delay_values = _numbers(data, f"{tr}.confirmation_delay_frames.values", source, low=0,
                                integer=True)
        delay_counts = _numbers(data, f"{tr}.confirmation_delay_frames.counts", source,
                                low=0)
        if len(delay_values) != len(delay_counts):
            raise InputError(f"{source}: field {tr}.confirmation_delay_frames: values and "
                             "counts differ in length")
        if delay_counts and not 0 < sum(delay_counts) < math.inf:
            raise InputError(f"{source}: field {tr}.confirmation_delay_frames.counts sum to "
                             f"{sum(delay_counts)}; give at least one positive, finite "
                             "count (or empty lists: a delay of 2 frames)")
        self.delay_values = np.array(delay_values or [2], int)
        counts = np.array(delay_counts or [1], float)
        self.delay_p = counts / counts.sum()
        self.p_loss = float(_number(data, f"{tr}.loss_per_frame", source, 0, 1))
        self.p_coast = float(_number(data, f"{tr}.coast_prob", source, 0, 1))
        self.p_switch = float(_number(data, f"{tr}.id_switch_per_frame", source, 0, 1))
        self.max_age = int(_number(data, f"{tr}.max_age_frames", source, low=0, integer=True))
        self.false_per_minute = float(_number(data, "false_tracks.per_minute", source, low=0))
        self.false_durations = np.array(_numbers(data, "false_tracks.duration_frames", source,
                                                 low=1, integer=True) or [1], int)
        boxes = _need(data, "false_tracks.boxes", list, source)
        if not all(isinstance(b, list) and len(b) == 4 and all(map(_is_number, b))
                   for b in boxes):
            raise InputError(f"{source}: field false_tracks.boxes must be [x1, y1, x2, y2] "
                             "rows of finite numbers")
        self.false_boxes = np.array(boxes, float).reshape(-1, 4)
        self.blind_zone_m = float(_number(data, "blind_zone.range_m", source, low=0))
        self.edges: EdgeTable | None = None
        self.border: BorderTable | None = None
        self.geometry: GeometryTable | None = None
        self.miss_lam: list[float] | None = None
        if self.version >= 2:
            self._check_v2(data, source, len(edges) - 1)
        # what `pem report` prints
        _need(data, "fitted_from.runs", list, source)
        for key in ("fitted_from.frames", "fitted_from.actor_frames", "false_tracks.count"):
            _number(data, key, source, low=0, integer=True)
        _number(data, "blind_zone.ahead_of_front_m", source, low=0)

    def _check_v2(self, data: dict, source: str, n_bins: int) -> None:
        """Check and load the version 2 sections (box_bias, miss_chain)."""
        for key in ("box_bias", "miss_chain"):
            if not isinstance(data.get(key), dict):
                raise InputError(f"{source}: field {key} is missing or not an object; a "
                                 "version 2 pem.json has box_bias and miss_chain (refit with "
                                 "`paddysim pem fit`, or give a version 1 file version 1)")
        bb = "box_bias"
        _number(data, f"{bb}.min_samples", source, low=1, integer=True)
        _numbers(data, f"{bb}.rho", source, 4, low=0, high=0.99)
        for key in ("mean", "std"):
            _numbers(data, f"{bb}.all.{key}", source, 4, low=0 if key == "std" else None)
        _number(data, f"{bb}.all.samples", source, low=0, integer=True)
        classes = _need(data, f"{bb}.classes", dict, source)
        for name in classes:
            for key in ("mean", "std"):
                _numbers(data, f"{bb}.classes.{name}.{key}", source, 4,
                         low=0 if key == "std" else None)
            _number(data, f"{bb}.classes.{name}.samples", source, low=0, integer=True)
        for i, c in enumerate(_need(data, f"{bb}.cells", list, source)):
            ok = isinstance(c, dict) and isinstance(c.get("class"), str) and \
                _is_int(c.get("range_bin")) and 0 <= c["range_bin"] < n_bins and \
                _is_int(c.get("samples")) and c["samples"] >= 0 and \
                all(isinstance(c.get(k), list) and len(c[k]) == 4 and all(map(_is_number, c[k]))
                    for k in ("mean", "std")) and min(c["std"]) >= 0
            if not ok:
                raise InputError(f"{source}: field {bb}.cells[{i}] needs class (string), "
                                 f"range_bin (0..{n_bins - 1}), samples (integer >= 0), mean "
                                 f"and std (4 finite numbers, std >= 0); got {c!r:.80}")
        self.edges = EdgeTable(data[bb])
        self.border = None if data.get("box_border") is None else \
            self._border(data, source, n_bins)
        if data.get("geometry") is not None:
            g = "geometry"
            for i, c in enumerate(_need(data, f"{g}.cells", list, source)):
                if not (isinstance(c, dict) and isinstance(c.get("class"), str)
                        and _is_int(c.get("range_bin")) and 0 <= c["range_bin"] < n_bins
                        and _is_int(c.get("samples")) and isinstance(c.get("mean"), list)
                        and len(c["mean"]) == 4 and all(map(_is_number, c["mean"]))):
                    raise InputError(f"{source}: field {g}.cells[{i}] needs class (string), "
                                     f"range_bin (0..{n_bins - 1}), samples (integer) and mean "
                                     f"(4 finite numbers); got {c!r:.80}")
            zone = _number(data, "blind_zone.range_m", source, low=0)
            self.geometry = GeometryTable(data[g], bins.range_bin(zone) if zone > 0 else 0)
        if data.get("visibility_stand_in") is not None:
            for key in ("stand_in", "in_image"):
                for field in ("bias", "mae"):
                    _number(data, f"visibility_stand_in.{key}.{field}", source)
            _number(data, "visibility_stand_in.samples", source, low=0, integer=True)
        mc = "miss_chain"
        counts = {k: _numbers(data, f"{mc}.{k}", source, n_bins, low=0, integer=True)
                  for k in ("after_hit", "miss_after_hit", "after_miss", "hit_after_miss")}
        if any(m > n for m, n in zip(counts["miss_after_hit"], counts["after_hit"], strict=True)) \
                or any(h > n for h, n in zip(counts["hit_after_miss"], counts["after_miss"],
                                             strict=True)):
            raise InputError(f"{source}: field {mc}: a transition count exceeds its "
                             "opportunities (miss_after_hit <= after_hit, hit_after_miss <= "
                             "after_miss)")
        _number(data, f"{mc}.min_opportunities", source, low=1, integer=True)
        self.miss_lam, self.miss_lam_pooled = persistence(data[mc])

    @staticmethod
    def _border(data: dict, source: str, n_bins: int) -> BorderTable:
        """Check and load the optional ``box_border`` section (:mod:`paddysim.pem.border`)."""
        bd = "box_border"
        _need(data, bd, dict, source)
        levels = _numbers(data, f"{bd}.levels", source, low=0, high=1)
        if len(levels) < 2 or any(b <= a for a, b in zip(levels, levels[1:], strict=False)):
            raise InputError(f"{source}: field {bd}.levels must hold at least two numbers "
                             "in 0..1, each above the one before")
        n = len(levels)
        if _need(data, f"{bd}.all", dict, source).get("quantiles") is not None:
            _numbers(data, f"{bd}.all.quantiles", source, n, low=0, high=1)
        for i, c in enumerate(_need(data, f"{bd}.cells", list, source)):
            q = c.get("quantiles") if isinstance(c, dict) else None
            ok = isinstance(c, dict) and isinstance(c.get("class"), str) and \
                _is_int(c.get("range_bin")) and 0 <= c["range_bin"] < n_bins and \
                isinstance(q, list) and len(q) == n and all(map(_is_number, q)) and \
                all(0 <= v <= 1 for v in q) and \
                all(b >= a for a, b in zip(q, q[1:], strict=False))
            if not ok:
                raise InputError(f"{source}: field {bd}.cells[{i}] needs class (string), "
                                 f"range_bin (0..{n_bins - 1}) and quantiles ({n} rising "
                                 f"numbers in 0..1); got {c!r:.80}")
        return BorderTable(data[bd])

    @classmethod
    def load(cls, path: str | Path | None = None) -> PerceptionErrorModel:
        """Read ``path`` (default: the shipped ``assets/pem/pem-v2.json``)."""
        path = Path(path) if path is not None else DEFAULT_FILE
        text = read_text_checked(path, "perception error model", MAX_BYTES)
        try:
            data = json.loads(text)
        except (json.JSONDecodeError, RecursionError, ValueError) as err:
            reason = "nested too deeply" if isinstance(err, RecursionError) else err
            raise InputError(f"{path}: not JSON ({reason})") from None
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
