"""summary.md and plots of a sweep: the figures of the finished runs aggregated by setting,
each as the mean and its 95 % interval (Student's t over the runs of the group).

Groups are the combinations of the settings that take more than one value among the
finished runs (all scenarios and seeds pooled); with several such settings each one is
also shown alone, and with several scenarios each scenario is shown apart. The plug-in
identity columns (``stack.detector``, ``stack.tracker`` …: name and file fingerprint, and
options) group like settings, unless the other varying settings already determine them
(``detector.kind`` swept over two plug-ins): then they are shown beside each group. Runs
whose report warned (a tracker that drops almost every detection) are listed. One PNG per
figure under ``plots/``: the group means with their intervals, one series per scenario.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

from paddysim.sweep.results import is_stack_column, setting_columns
from paddysim.util.fileio import atomic_path, write_text_atomic
from perception.tables import markdown_table

TABLE_FIGURES = ("mIoU", "AP50", "precision", "recall", "MOTA", "IDF1", "HOTA", "IDSW",
                 "FP", "FN", "e2e_fps")
PLOT_FIGURES = ("mIoU", "AP50", "MOTA", "IDF1", "HOTA", "IDSW", "e2e_fps")
MAX_FAILED_LISTED = 50
MAX_WARNINGS_LISTED = 50


def mean_ci(values: Sequence[float], level: float = 0.95) -> tuple[float, float | None]:
    """The mean and the half-width of its ``level`` interval (None for fewer than 2)."""
    n = len(values)
    if n == 0:
        return math.nan, None
    mean = sum(values) / n
    if n < 2:
        return mean, None
    from scipy.stats import t

    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    return mean, float(t.ppf(0.5 + level / 2, n - 1)) * sd / math.sqrt(n)


def _number(text) -> float | None:
    try:
        value = float(text)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def varying_settings(rows: Sequence[dict], columns: Sequence[str]) -> list[str]:
    """The setting columns with more than one value among ``rows``."""
    return [c for c in setting_columns(columns) if len({r.get(c, "") for r in rows}) > 1]


def group_rows(rows: Sequence[dict], keys: Sequence[str]) -> dict[tuple, list[dict]]:
    """Rows by their values of ``keys``, in first-seen order."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(r.get(k, "") for k in keys), []).append(r)
    return groups


def aggregate(rows: Sequence[dict], figures: Sequence[str] = TABLE_FIGURES
              ) -> dict[str, tuple[float, float | None, int]]:
    """figure → (mean, 95 % half-width or None, runs counted)."""
    out = {}
    for fig in figures:
        values = [v for v in (_number(r.get(fig)) for r in rows) if v is not None]
        mean, half = mean_ci(values)
        out[fig] = (mean, half, len(values))
    return out


def _fmt(mean: float, half: float | None) -> str:
    if math.isnan(mean):
        return "–"
    digits = 2 if abs(mean) >= 10 else 3
    return f"{mean:.{digits}f}" + (f" ± {half:.{digits}f}" if half is not None else "")


def determined(rows: Sequence[dict], keys: Sequence[str], column: str) -> bool:
    """Whether ``column`` takes one value within each group of ``rows`` by ``keys``."""
    return bool(keys) and all(len({r.get(column, "") for r in members}) <= 1
                              for members in group_rows(rows, keys).values())


def split_stack_columns(rows: Sequence[dict], varying: Sequence[str]
                        ) -> tuple[list[str], list[str]]:
    """(group keys, columns shown beside the groups): a varying plug-in identity column
    that the other varying settings determine is shown, not grouped by."""
    others = [c for c in varying if not is_stack_column(c)]
    shown = [c for c in varying if is_stack_column(c) and determined(rows, others, c)]
    return [c for c in varying if c not in shown], shown


def _table(title: str, rows: Sequence[dict], keys: Sequence[str],
           extra: Sequence[str] = ()) -> list[str]:
    lines = [f"## {title}", ""]
    head = (list(keys) or ["group"]) + list(extra)
    body = []
    for values, members in group_rows(rows, keys).items():
        agg = aggregate(members)
        label = [str(v) for v in values] or ["all runs"]
        label += [", ".join(dict.fromkeys(str(r.get(c, "")) for r in members)) for c in extra]
        body.append(label + [str(len(members))] + [_fmt(m, h) for m, h, _ in agg.values()])
    lines.append(markdown_table(head + ["runs"] + list(TABLE_FIGURES), body))
    return lines + [""]


def write_summary(out_dir: str | os.PathLike, columns: Sequence[str],
                  rows: Sequence[dict]) -> Path:
    """Write ``summary.md`` (and ``plots/*.png``) for the latest row of every run."""
    out = Path(out_dir)
    ok = [r for r in rows if r.get("status") == "ok"]
    failed = [r for r in rows if r.get("status") != "ok"]
    # a replay's source folder differs on every run: a label, not a setting to group by
    settings = [c for c in setting_columns(columns) if c != "replay"]
    varying, shown = split_stack_columns(
        ok or rows, [c for c in varying_settings(ok or rows, columns) if c != "replay"])
    scenarios = list(dict.fromkeys(r.get("scenario", "") for r in rows))
    lines = ["# Sweep summary", "",
             f"- runs: {len(rows)} ({len(ok)} ok, {len(failed)} failed)",
             f"- scenarios: {', '.join(scenarios) or '–'}",
             f"- seeds: {len({(r.get('scenario'), r.get('seed')) for r in rows})} "
             "scenario-seed pairs",
             "- figures: mean ± half-width of the 95 % interval (Student's t) over the "
             "finished runs of each group", ""]
    constant = [c for c in settings if c not in varying and c not in shown]
    if constant:
        sample = (ok or rows)[0] if rows else {}
        lines += ["Settings common to all runs: "
                  + ", ".join(f"`{c}={sample.get(c, '')}`" for c in constant), ""]
    if ok:
        lines += _table("By setting" if varying else "All runs", ok, varying, shown)
        if len(varying) > 1:
            for key in varying:
                lines += _table(f"By {key}", ok, [key],
                                [c for c in shown if determined(ok, [key], c)])
        if len(scenarios) > 1:
            lines += _table("By scenario", ok, ["scenario"] + varying, shown)
        plots = write_plots(out / "plots", ok, varying)
        if plots:
            lines += ["## Plots", ""] + [f"![{p.stem}](plots/{p.name})" for p in plots] + [""]
    warned = [r for r in ok if r.get("warnings")]
    if warned:
        lines += [f"## Warnings ({len(warned)} of {len(ok)} finished runs)", "", markdown_table(
            ["run_key", "warnings"],
            [[str(r.get("run_key", "")), str(r["warnings"])[:400]]
             for r in warned[:MAX_WARNINGS_LISTED]])]
        if len(warned) > MAX_WARNINGS_LISTED:
            lines.append(f"\n… and {len(warned) - MAX_WARNINGS_LISTED} more (see results.csv)")
        lines.append("")
    if failed:
        lines += ["## Failed runs", "", markdown_table(
            ["run_key", *settings, "error"],
            [[str(r.get("run_key", "")), *[str(r.get(c, "")) for c in settings],
              str(r.get("error", ""))[:200]] for r in failed[:MAX_FAILED_LISTED]])]
        if len(failed) > MAX_FAILED_LISTED:
            lines.append(f"\n… and {len(failed) - MAX_FAILED_LISTED} more (see results.csv)")
        lines.append("")
    return write_text_atomic(out / "summary.md", "\n".join(lines))


def write_plots(plot_dir: Path, ok: Sequence[dict], varying: Sequence[str]) -> list[Path]:
    """One PNG per figure: group means with 95 % intervals, a series per scenario."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = list(group_rows(ok, varying))
    labels = ["\n".join(f"{k}={v}" for k, v in zip(varying, g, strict=True)) or "all runs"
              for g in groups]
    scenarios = list(dict.fromkeys(r.get("scenario", "") for r in ok))
    plot_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for fig_name in PLOT_FIGURES:
        if not any(_number(r.get(fig_name)) is not None for r in ok):
            continue
        fig, ax = plt.subplots(figsize=(max(4.0, 1.2 * len(groups) + 2), 3.6))
        width = 0.8 / max(1, len(scenarios))
        for i, name in enumerate(scenarios):
            by_group = group_rows([r for r in ok if r.get("scenario") == name], varying)
            xs, means, halves = [], [], []
            for j, g in enumerate(groups):
                mean, half, n = aggregate(by_group.get(g, []), [fig_name])[fig_name]
                if n:
                    xs.append(j + (i - (len(scenarios) - 1) / 2) * width)
                    means.append(mean)
                    halves.append(half or 0.0)
            ax.errorbar(xs, means, yerr=halves, fmt="o", capsize=4, label=name)
        ax.set_xticks(range(len(groups)), labels, fontsize=7)
        ax.set_ylabel(fig_name)
        ax.set_title(f"{fig_name}: mean and 95 % interval")
        ax.grid(axis="y", alpha=0.3)
        if len(scenarios) > 1:
            ax.legend(fontsize=7)
        fig.tight_layout()
        path = plot_dir / f"{fig_name}.png"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=100)
        plt.close(fig)
        paths.append(path)
    return paths
