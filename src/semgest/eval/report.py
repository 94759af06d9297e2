"""The Markdown report of ``semgest eval synth`` with matplotlib PNG plots.

``report.md`` holds the Table 2 analogue (mean +- std over runs), the settings, and two
plots: ``metrics.png`` (one panel per metric, a bar per system with its std) and
``beats.png`` (upper-body speed of the first test item for each system, with its motion
beats and the audio beats, i.e. what BeatAlign measures).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from semgest.eval.metrics import joint_speed, motion_beats
from semgest.eval.motion_stats import compare_statistics, statistics_table
from semgest.io_utils import write_text_atomic

SYSTEM_LABELS = {
    "ground_truth": "GT",
    "ours": "Ours",
    "ours_no_semantic": "Ours (w/o semantic alignment)",
    "ours_naive_indexer": "Ours (w/ naive indexer)",
}
PLOT_LABELS = {"ground_truth": "GT", "ours": "Ours", "ours_no_semantic": "Ours\nw/o sem.",
               "ours_naive_indexer": "Ours\nnaive ids"}
COLUMNS = (("fgd", "FGD ↓"), ("sc", "SC ↑"), ("beat_align", "BeatAlign ↑"),
           ("l1_diversity", "L1 div ↑"))


def _pyplot():
    matplotlib.use("Agg")  # plots go to files: no display needed
    return plt


def fmt(cell: dict[str, Any] | None, runs: int) -> str:
    if cell is None:
        return "-"
    if runs <= 1 or len(cell.get("values", [])) <= 1:
        return f"{cell['mean']:.3f}"
    return f"{cell['mean']:.3f} ± {cell['std']:.3f}"


def markdown_table(result: dict[str, Any]) -> str:
    lines = ["| System | " + " | ".join(c[1] for c in COLUMNS) + " |",
             "|---|" + "---:|" * len(COLUMNS)]
    for system, row in result["table"].items():
        label = SYSTEM_LABELS.get(system, system)
        cells = [fmt(row.get(key), result["runs"]) for key, _ in COLUMNS]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def encoder_note(kind: str, info: dict[str, Any] | None) -> str:
    """``FGD encoder: `path` (packaged; trained on `data`, step N)``, or none given."""
    if info is None:
        return f"{kind} encoder: none (`-` in its column)"
    where = "packaged, " if info.get("packaged") else ""
    step = f", step {info['step']}" if info.get("step") is not None else ""
    licence = (" **Trained on third-party data: research use only.**"
               if info.get("third_party_data") else "")
    return f"{kind} encoder: `{info['path']}` ({where}trained on `{info['data']}`{step}).{licence}"


def omitted_notes(result: dict[str, Any]) -> list[str]:
    return [f"- **{SYSTEM_LABELS.get(system, system)}: not in the table.** {why}."
            for system, why in (result.get("omitted") or {}).items()]


def plot_metrics(result: dict[str, Any], path: Path) -> Path:
    plt = _pyplot()
    systems = list(result["table"])
    fig, axes = plt.subplots(1, len(COLUMNS), figsize=(4 * len(COLUMNS), 3.6))
    for ax, (key, title) in zip(axes, COLUMNS, strict=True):
        means = [(result["table"][s].get(key) or {}).get("mean", np.nan) for s in systems]
        stds = [(result["table"][s].get(key) or {}).get("std", 0.0) for s in systems]
        ax.bar(range(len(systems)), means, yerr=stds, capsize=4,
               color=[f"C{k}" for k in range(len(systems))])
        ax.set_xticks(range(len(systems)))
        ax.set_xticklabels([PLOT_LABELS.get(s, s) for s in systems], fontsize=8)
        ax.set_title(title)
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(f"{result.get('data')}: {result['items']} items, {result['runs']} runs")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_beats(item, motions: dict[str, Any], path: Path, seconds: float = 12.0) -> Path:
    plt = _pyplot()
    beats = item.audio_beat_times()
    fig, axes = plt.subplots(len(motions), 1, figsize=(10, 1.8 * len(motions) + 0.6),
                             sharex=True, squeeze=False)
    for ax, (system, motion) in zip(axes[:, 0], motions.items(), strict=True):
        speed = joint_speed(motion)
        t = np.arange(len(speed)) / motion.fps
        keep = t <= seconds
        ax.plot(t[keep], speed[keep], lw=1, color="C0")
        for b in beats[beats <= seconds]:
            ax.axvline(b, color="C3", lw=0.8, alpha=0.6)
        mb = motion_beats(motion)
        mb = mb[mb <= seconds]
        ax.plot(mb, np.interp(mb, t, speed), "v", color="k", ms=4)
        ax.set_ylabel(SYSTEM_LABELS.get(system, system).replace(" (", "\n("), fontsize=7)
    axes[-1, 0].set_xlabel("seconds (red: audio beats, triangles: motion beats)")
    fig.suptitle(f"upper-body speed, {item.name}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def motion_statistics_section(result: dict[str, Any]) -> list[str]:
    """How lifelike each system moves (:mod:`semgest.eval.motion_stats`), mean over items
    and runs, each beside the ground truth when the data has it."""
    stats = result.get("motion_statistics") or {}
    reference = stats.get("ground_truth")
    lines = []
    for system, values in stats.items():
        if system == "ground_truth":
            continue
        rows = compare_statistics(values, reference)
        names = (system, "ground truth")
        lines += [f"## Motion statistics: {system}", "", statistics_table(rows, names), ""]
    return lines


def write_report(result: dict[str, Any], out_dir: str | Path, *, example_item=None,
                 example_motions: dict[str, Any] | None = None) -> Path:
    """Write ``report.md`` (+ PNGs) into ``out_dir``; returns the report's path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    plot_metrics(result, out / "metrics.png")
    images = ["![metrics](metrics.png)"]
    if example_item is not None and example_motions:
        plot_beats(example_item, example_motions, out / "beats.png")
        images.append("![beats](beats.png)")
    encoders = result.get("encoders") or {}
    fgd_note = (f"FGD's real side: {result['fgd_real_side']}." if result.get("fgd_real_side")
                else "FGD: no real motion to compare against (no ground truth, no reference).")
    text = "\n".join([
        "# Synthesis evaluation (Table 2 analogue)", "",
        f"Data `{result.get('data')}`: {result['items']} items, {result['segments']} "
        f"sentence segments; {result['runs']} runs (seeds {result['seed']}.."
        f"{result['seed'] + result['runs'] - 1}), mean ± std over runs.", "",
        markdown_table(result), "",
        *omitted_notes(result),
        f"- {fgd_note}",
        f"- {encoder_note('FGD', encoders.get('fgd'))}",
        f"- {encoder_note('SC', encoders.get('sc'))}",
        *([f"- Naive-indexer retriever adapter: `{result['naive_adapter']}`."]
          if result.get("naive_adapter") else []),
        f"- BeatAlign: BEAT's definition, sigma = {result['beat_align_sigma_s']} s, motion "
        "beats = minima of mean upper-body joint speed; audio beats from "
        "`semgest.audio.beats`.",
        "- L1 div: mean pairwise L1 of root-relative joint positions between sentence "
        "segments (cm).", "",
        *motion_statistics_section(result),
        *images, "",
    ])
    path = out / "report.md"
    write_text_atomic(path, text)
    return path
