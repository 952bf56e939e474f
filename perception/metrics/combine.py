"""Figures over several sequences, combined as TrackEval combines them: counts first.

TrackEval does not average per-sequence IDF1 or HOTA: it sums each metric's counts over
the sequences, then computes the metric once from the sums (``combine_sequences``):

- CLEAR: ``CLR_TP, CLR_FN, CLR_FP, IDSW, MT, PT, ML, Frag, CLR_Frames`` and ``MOTP_sum``
  summed, then MOTA, MOTP, ... from them;
- Identity: ``IDTP, IDFN, IDFP`` summed, then IDF1, IDP, IDR;
- HOTA, per alpha: ``HOTA_TP, HOTA_FN, HOTA_FP`` summed; ``AssA``, ``AssRe``, ``AssPr``
  and ``LocA`` averaged weighted by each sequence's ``HOTA_TP``; then DetA, HOTA, ...,
  reported (as for one sequence) as the mean over the 19 alphas.

:func:`sequence_counts` keeps what one sequence contributes (JSON-ready: plain ints,
floats and lists of 19 floats, ``AssA × HOTA_TP`` and the like stored as the products);
:func:`combine_counts` turns a list of them into figures, equal to TrackEval's to the
last bit. The unweighted mean of per-sequence figures (:func:`mean_of`) is the other,
different reading: every sequence counts once, however long.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from perception.errors import InputError
from perception.metrics.clear import CLEAR
from perception.metrics.hota import ALPHAS, HOTA
from perception.metrics.identity import Identity

HOTA_SUMMED = ("HOTA_TP", "HOTA_FN", "HOTA_FP")
HOTA_WEIGHTED = ("AssA", "AssRe", "AssPr", "LocA")
"""Averaged over sequences weighted by ``HOTA_TP`` (stored as ``<field>_x_TP``)."""

FIGURES = ("MOTA", "MOTP", "IDF1", "IDP", "IDR", "HOTA", "DetA", "AssA", "LocA", "DetRe",
           "DetPr", "AssRe", "AssPr", "IDSW", "Frag", "FP", "FN", "MT", "ML", "PT", "CLR_TP",
           "IDTP", "IDFP", "IDFN")
"""The keys of :func:`combine_counts`, named as in :func:`~perception.metrics.score.evaluate_sequence`."""


def sequence_counts(clear: Mapping, ident: Mapping, hota: Mapping) -> dict:
    """What one sequence adds to a combination, from the three metrics' ``eval_sequence``.

    Returns ``{"CLEAR": {count: int, "MOTP_sum": float}, "Identity": {count: int},
    "HOTA": {"HOTA_TP" | "HOTA_FN" | "HOTA_FP" | "<AssA|AssRe|AssPr|LocA>_x_TP":
    [19 floats]}}``.
    """
    tp = np.asarray(hota["HOTA_TP"], dtype=float)
    return {
        "CLEAR": {**{k: int(clear[k]) for k in CLEAR.integer_fields},
                  "MOTP_sum": float(clear["MOTP_sum"])},
        "Identity": {k: int(ident[k]) for k in Identity.integer_fields},
        "HOTA": {**{k: np.asarray(hota[k], dtype=float).tolist() for k in HOTA_SUMMED},
                 **{f"{k}_x_TP": (np.asarray(hota[k], dtype=float) * tp).tolist()
                    for k in HOTA_WEIGHTED}},
    }


def _checked(counts: Sequence[Mapping]) -> list[Mapping]:
    n_a = len(ALPHAS)
    out = []
    for k, c in enumerate(counts):
        try:
            ok = all(len(c["HOTA"][f]) == n_a for f in HOTA_SUMMED) and all(
                len(c["HOTA"][f"{f}_x_TP"]) == n_a for f in HOTA_WEIGHTED) and all(
                f in c["CLEAR"] for f in CLEAR.integer_fields) and all(
                f in c["Identity"] for f in Identity.integer_fields)
        except (KeyError, TypeError):
            ok = False
        if not ok:
            raise InputError(f"tracking counts of sequence {k + 1}: not the layout of "
                             "sequence_counts (CLEAR, Identity and HOTA blocks with "
                             f"{n_a} values per alpha); rescore the run to rewrite them.")
        out.append(c)
    return out


def combine_counts(counts: Iterable[Mapping]) -> dict[str, float | int]:
    """TrackEval's combined figures over sequences (keys: :data:`FIGURES`).

    Args:
        counts: one :func:`sequence_counts` dict per sequence (at least one).
    """
    counts = _checked(list(counts))
    if not counts:
        raise InputError("combined tracking figures need at least one scored sequence.")
    clear: dict = {f: sum(c["CLEAR"][f] for c in counts) for f in CLEAR.integer_fields}
    clear["MOTP_sum"] = sum(c["CLEAR"]["MOTP_sum"] for c in counts)
    clear = CLEAR._final(clear)
    ident = Identity._final({f: sum(c["Identity"][f] for c in counts)
                             for f in Identity.integer_fields})
    hota: dict = {f: sum(np.asarray(c["HOTA"][f], dtype=float) for c in counts)
                  for f in HOTA_SUMMED}
    weight = np.maximum(1.0, hota["HOTA_TP"])
    for f in ("AssRe", "AssPr", "AssA"):
        hota[f] = sum(np.asarray(c["HOTA"][f"{f}_x_TP"], dtype=float) for c in counts) / weight
    loca = sum(np.asarray(c["HOTA"]["LocA_x_TP"], dtype=float) for c in counts)
    hota["LocA"] = np.maximum(1e-10, loca) / np.maximum(1e-10, hota["HOTA_TP"])
    hota = HOTA._final(hota)
    out: dict[str, float | int] = {
        "MOTA": float(clear["MOTA"]), "MOTP": float(clear["MOTP"]),
        "IDF1": float(ident["IDF1"]), "IDP": float(ident["IDP"]), "IDR": float(ident["IDR"]),
    }
    for f in ("HOTA", "DetA", "AssA", "LocA", "DetRe", "DetPr", "AssRe", "AssPr"):
        out[f] = float(np.mean(hota[f]))
    out.update({"IDSW": int(clear["IDSW"]), "Frag": int(clear["Frag"]),
                "FP": int(clear["CLR_FP"]), "FN": int(clear["CLR_FN"]),
                "MT": int(clear["MT"]), "ML": int(clear["ML"]), "PT": int(clear["PT"]),
                "CLR_TP": int(clear["CLR_TP"]), "IDTP": int(ident["IDTP"]),
                "IDFP": int(ident["IDFP"]), "IDFN": int(ident["IDFN"])})
    return out


def mean_of(values: Iterable[float | int | None]) -> float | None:
    """The unweighted mean of the numbers given (``None`` entries left out); ``None`` if
    there are none."""
    kept = [float(v) for v in values if v is not None]
    return sum(kept) / len(kept) if kept else None
