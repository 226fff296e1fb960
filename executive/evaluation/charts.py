"""The thesis's Figures 39 and 40 redrawn beside ours: successes vs failures per thickness, and
failures due to vision vs planning (blue planning, orange vision, as in the thesis)."""

from __future__ import annotations

import pathlib
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from executive.evaluation.summary import THESIS_SUCCESS, THESIS_TRIALS, thesis_failures  # noqa: E402

BLUE, ORANGE, GREEN, RED, GREY = "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#bbbbbb"


def _thicknesses(summary: dict[str, Any]) -> list[float]:
    ours = {v["thickness_in"] for v in summary["thickness"].values()}
    return sorted(ours | set(THESIS_SUCCESS), reverse=True)


def _ours(summary: dict[str, Any], t_in: float) -> dict[str, Any] | None:
    for v in summary["thickness"].values():
        if abs(v["thickness_in"] - t_in) < 1e-6:
            return v
    return None


def _ours_title(summary: dict[str, Any]) -> str:
    return f"wireclear sim, method {summary['method']}, gate {summary.get('gate', 'mission')}"


def successes_chart(summary: dict[str, Any], path: pathlib.Path) -> None:
    ts = _thicknesses(summary)
    x = np.arange(len(ts))
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, who in zip(axes, ("thesis", "ours"), strict=True):
        succ, fail, missing = [], [], []
        for t in ts:
            if who == "thesis":
                rate = THESIS_SUCCESS.get(t)
                s = round(rate * THESIS_TRIALS) if rate is not None else 0
                succ.append(s)
                fail.append(THESIS_TRIALS - s if rate is not None else 0)
            else:
                o = _ours(summary, t)
                succ.append(o["successes"] if o else 0)
                fail.append(o["failures"]["total"] if o else 0)
                if o is None:
                    missing.append(len(succ) - 1)
        b1 = ax.bar(x - 0.18, succ, 0.36, color=GREEN, label="successes")
        b2 = ax.bar(x + 0.18, fail, 0.36, color=RED, label="failures")
        ax.bar_label(b1, ["" if i in missing else str(v) for i, v in enumerate(succ)],
                     fontsize=8)
        ax.bar_label(b2, ["" if i in missing else str(v) for i, v in enumerate(fail)],
                     fontsize=8)
        for i in missing:
            ax.text(x[i], 0.5, "not run", ha="center", fontsize=8, color="0.4")
        ax.set_xticks(x, [f"{t:g} in" for t in ts])
        ax.set_xlabel("wire thickness")
        ax.set_ylabel("trials")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        n = (f"{THESIS_TRIALS} trials per wire" if who == "thesis" else
             "trials per wire: " + ", ".join(f"{k} {v['trials']}"
                                             for k, v in summary["thickness"].items()))
        ax.set_title(("Thesis (hardware), Fig. 39" if who == "thesis" else
                      _ours_title(summary)) + f"\n{n}", fontsize=10)
        ax.legend(fontsize=8)
        ax.margins(y=0.15)
    fig.suptitle("Successes vs failures per wire thickness")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def failures_chart(summary: dict[str, Any], path: pathlib.Path) -> None:
    ts = _thicknesses(summary)
    x = np.arange(len(ts))
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    top = 3
    for ax, who in zip(axes, ("thesis", "ours"), strict=True):
        plan: list[int] = []
        vis: list[int] = []
        unknown: list[int] = []
        missing: list[int] = []
        for t in ts:
            if who == "thesis":
                f = thesis_failures(t) or {"total": 0, "vision": 0, "planning": 0}
                vision, planning = f["vision"], f["planning"]  # both None or neither
                if vision is None or planning is None:
                    plan.append(0)
                    vis.append(0)
                    unknown.append(f["total"] or 0)
                else:
                    plan.append(planning)
                    vis.append(vision)
                    unknown.append(0)
            else:
                o = _ours(summary, t)
                plan.append(o["failures"]["planning"] if o else 0)
                vis.append(o["failures"]["vision"] if o else 0)
                unknown.append(0)
                if o is None:
                    missing.append(len(plan) - 1)
        ax.bar(x, plan, 0.5, color=BLUE, label="planning")
        ax.bar(x, vis, 0.5, bottom=plan, color=ORANGE, label="vision")
        if any(unknown):
            ax.bar(x, unknown, 0.5, color=GREY, hatch="//",
                   label="split not in the text (figure lost)")
        for i in range(len(ts)):
            total = plan[i] + vis[i] + unknown[i]
            ax.text(x[i], total + 0.1, "not run" if i in missing else f"{total}",
                    ha="center", fontsize=8, color="0.4" if i in missing else "black")
            top = max(top, total + 2)
        ax.set_xticks(x, [f"{t:g} in" for t in ts])
        ax.set_xlabel("wire thickness")
        ax.set_ylabel("failures")
        ax.set_title("Thesis (hardware), Fig. 40" if who == "thesis" else
                     _ours_title(summary), fontsize=10)
        ax.legend(fontsize=8)
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    axes[0].set_ylim(0, top)
    fig.suptitle("Failures due to vision vs planning")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
