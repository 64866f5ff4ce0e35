"""Pictures of a study: the door's right-action rate over beta x uncertainty, a task study's values of
U - Delta x cost beside lookahead's, and the Sobol' indices."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from .design import StudyDesign
from .summary import Cell, Indices

if TYPE_CHECKING:
    from .task_study import TaskStudy, TaskSummary


def draw(cells: Sequence[Cell], design: StudyDesign, path: str, indices: Sequence[Indices] = ()) -> None:
    """A PNG: the heatmap of the right-action rate, and beside it the indices when there are any."""
    from matplotlib.figure import Figure

    panels = 1 + len(indices)
    fig = Figure(figsize=(6.0 + 4.5 * len(indices), 4.8))
    ax = fig.add_subplot(1, panels, 1)
    rates = np.array([[c.rate for c in cells if c.beta == b and c.uncertainty == u][0]
                      for u in design.uncertainties for b in design.betas]).reshape(
        len(design.uncertainties), len(design.betas))
    image = ax.imshow(rates, origin="lower", aspect="auto", vmin=0.0, vmax=1.0, cmap="RdYlGn")
    ax.set_xticks(range(len(design.betas)), [f"{b:g}" for b in design.betas])
    ax.set_yticks(range(len(design.uncertainties)), [f"{u:g}" for u in design.uncertainties])
    ax.set_xlabel("door angle beta [deg]")
    ax.set_ylabel("positional uncertainty [m]")
    per_cell = max((c.episodes for c in cells), default=0)
    ax.set_title(f"right actuator action, {design.world} world ({per_cell} episodes per cell)")
    if rates.size <= 150:
        for i in range(rates.shape[0]):
            for j in range(rates.shape[1]):
                if np.isfinite(rates[i, j]):
                    ax.text(j, i, f"{rates[i, j]:.2f}", ha="center", va="center", fontsize=7)
    fig.colorbar(image, ax=ax, label="right-action rate")
    _indices(fig, panels, indices)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def draw_task(values: "Sequence[float] | np.ndarray", summary: "TaskSummary", task: str, path: str,
              indices: Sequence[Indices] = ()) -> None:
    """A PNG: the histogram of U - Delta x cost over the episodes, its mean and 95 % interval, lookahead's
    myopic and optimal values when there are any, and beside it the indices."""
    from matplotlib.figure import Figure

    panels = 1 + len(indices)
    fig = Figure(figsize=(6.0 + 4.5 * len(indices), 4.8))
    ax = fig.add_subplot(1, panels, 1)
    ax.hist(values, bins=min(40, max(5, len(set(values)))), color="#9ab", edgecolor="#567")
    ax.axvline(summary.mean, color="black", label=f"mean {summary.mean:.4g}")
    ax.axvspan(summary.low, summary.high, color="black", alpha=0.15, label="95% interval of the mean")
    if summary.lookahead is not None:
        ax.axvline(summary.lookahead.myopic, color="tab:blue", linestyle="--",
                   label=f"lookahead myopic {summary.lookahead.myopic:.4g}")
        ax.axvline(summary.lookahead.optimal, color="tab:red", linestyle=":",
                   label=f"lookahead optimal {summary.lookahead.optimal:.4g}")
    ax.set_xlabel("U(action, truth) - Delta x sensing cost")
    ax.set_ylabel("episodes")
    ax.set_title(f"task {task}, model world ({summary.episodes} episodes)")
    ax.legend(fontsize=7)
    _indices(fig, panels, indices)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def _indices(fig, panels: int, indices: Sequence[Indices]) -> None:
    """One bar panel of first- and total-order indices per output, after the first panel."""
    for k, ind in enumerate(indices, start=2):
        bx = fig.add_subplot(1, panels, k)
        x = np.arange(len(ind.names))
        bx.bar(x - 0.2, ind.first, 0.4, yerr=ind.first_conf, label="first order S1", capsize=3)
        bx.bar(x + 0.2, ind.total, 0.4, yerr=ind.total_conf, label="total order ST", capsize=3)
        bx.set_xticks(x, list(ind.names), rotation=20, ha="right", fontsize=7)
        bx.set_ylim(0, max(1.0, max([*ind.total, *ind.first], default=0) * 1.15))
        what = {"right_rate": "right-action rate", "sensing_time": "sensing time",
                "net_value": "U - Delta x cost"}.get(ind.output, ind.output)
        bx.set_title(f"Sobol' indices of the {what}")
        bx.legend(fontsize=7)


def draw_over_episodes(right: Mapping[str, Sequence[bool]], design: "TaskStudy", path: str) -> None:
    """A PNG: each planner's right-action rate over the episodes (a moving mean over a window of about a
    twentieth of them), and the share of each worn model's reports that carry no information."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 4.6))
    ax = fig.add_subplot(1, 1, 1)
    n = max((len(v) for v in right.values()), default=0)
    window = max(5, n // 20)
    colours = {"fixed": "tab:red", "learning": "tab:blue", "oracle": "black"}
    for name, flags in right.items():
        values = np.asarray(flags, dtype=float)
        if len(values) < window:
            continue
        mean = np.convolve(values, np.ones(window) / window, mode="valid")
        ax.plot(np.arange(window - 1, len(values)), mean, label=name, color=colours.get(name),
                linestyle="--" if name == "oracle" else "-", linewidth=1.6)
    ax.set_ylim(0.0, 1.0)
    ax.set_xlabel("episode")
    ax.set_ylabel(f"right-action rate (moving mean of {window})")
    if design.wear:
        worn = ax.twinx()
        ages = np.arange(n)
        for w in design.wear:
            worn.plot(ages, np.minimum(1.0, w.rate * ages), color="grey", linestyle=":", linewidth=1.2,
                      label=f"{w.model} worn")
        worn.set_ylim(0.0, 1.0)
        worn.set_ylabel("share of worn reports", color="grey")
        worn.legend(loc="lower right", fontsize=8)
    ax.legend(loc="lower left", fontsize=8)
    worn_text = ", ".join(f"{w.model} wearing {w.rate:g}/episode" for w in design.wear)
    ax.set_title(f"task {design.task}: {', '.join(right)}" + (f" ({worn_text})" if worn_text else ""), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


#: The colour of each door module in a picture of which module is chosen.
MODULE_COLOURS = {"": "#dddddd", "finder": "#4c72b0", "beta_est": "#dd8452", "pinger": "#55a868", "camera": "#c44e52",
                  "lidar": "#8172b3", "touch": "#937860"}


def draw_first_modules(panels: Mapping[str, Sequence[Cell]], design: StudyDesign, path: str) -> None:
    """A PNG, one panel per planner: per (beta, uncertainty) cell, the module granted first most often (the best
    ratio of the first cycle), coloured by module and labelled with how often; grey where none was granted."""
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    found = {c.first for cells in panels.values() for c in cells}
    order = ["", *(n for n in MODULE_COLOURS if n), *sorted(found - set(MODULE_COLOURS))]
    colours = ListedColormap([MODULE_COLOURS.get(n, "#999999") for n in order])
    fig = Figure(figsize=(1.0 + 5.2 * len(panels), 4.8))
    for k, (name, cells) in enumerate(panels.items(), 1):
        ax = fig.add_subplot(1, len(panels), k)
        at = {(c.beta, c.uncertainty): c for c in cells}
        grid = np.array([[order.index(at[(b, u)].first) for b in design.betas] for u in design.uncertainties])
        ax.imshow(grid, origin="lower", aspect="auto", cmap=colours, vmin=-0.5, vmax=len(order) - 0.5)
        if grid.size <= 150:
            for i, u in enumerate(design.uncertainties):
                for j, b in enumerate(design.betas):
                    cell = at[(b, u)]
                    share = cell.first_count / cell.episodes if cell.episodes else 0.0
                    ax.text(j, i, f"{cell.first or 'none'}\n{share:.0%}", ha="center", va="center", fontsize=7)
        ax.set_xticks(range(len(design.betas)), [f"{b:g}" for b in design.betas])
        ax.set_yticks(range(len(design.uncertainties)), [f"{u:g}" for u in design.uncertainties])
        ax.set_xlabel("door angle beta [deg]")
        ax.set_ylabel("positional uncertainty [m]")
        per_cell = max((c.episodes for c in cells), default=0)
        ax.set_title(f"{name}: module granted first ({per_cell} per cell)", fontsize=10)
    used = [n for n in order if n and n in found]
    fig.legend(handles=[Patch(color=MODULE_COLOURS.get(n, "#999999"), label=n) for n in used], loc="lower center",
               ncol=max(1, len(used)), fontsize=8)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(path, dpi=110)
