"""Pictures of a sensitivity analysis: the EVSIs' tornado, and two-way decision regions (sec. 9.3)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from sensorplan.descriptions.compile import Compiled
from sensorplan.influence import engines

from .sensitivity import Parameter, Sensitivity, with_parameter

#: Points per side of the two-way picture's grid (a picture, so a grid is fine).
GRID = 121


def tornado(results: Sequence[Sensitivity], now: Mapping[str, float], path: str, shown: int = 12) -> None:
    """One tornado per model: its EVSI at each parameter's -10 % and +10 %, widest effect on top.

    The bars start at the model's EVSI ``now``, in the task as given.
    """
    from matplotlib.figure import Figure

    models = sorted({m for r in results for m in r.evsi})
    fig = Figure(figsize=(8, max(2.5, 0.32 * shown + 1.2) * max(len(models), 1)))
    for k, model in enumerate(models or ["(no requests)"]):
        ax = fig.add_subplot(max(len(models), 1), 1, k + 1)
        rows = [(r.parameter.name, *r.evsi[model]) for r in results if model in r.evsi]
        rows.sort(key=lambda row: abs(row[2] - row[1]))
        rows = [row for row in rows if abs(row[2] - row[1]) > 0][-shown:] or rows[-shown:]
        base = now.get(model, 0.0)
        for y, (name, low, high) in enumerate(rows):
            for value, colour, offset in ((low, "tab:orange", -0.2), (high, "tab:blue", 0.2)):
                ax.barh(y + offset, value - base, left=base, height=0.4, color=colour, alpha=0.85)
        ax.set_yticks(range(len(rows)), [name for name, _, _ in rows], fontsize=8)
        ax.axvline(base, color="k", linewidth=0.8)
        ax.set_title(f"EVSI of {model}: each parameter at -10 % (orange) and +10 % (blue)", fontsize=9)
        ax.set_xlabel("EVSI")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def two_way(compiled: Compiled, first: Parameter, second: Parameter, path: str) -> None:
    """The best actuator action now over a grid of two parameters, each over +-50 % (or its domain)."""
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure

    def span(p: Parameter) -> np.ndarray:
        low, high = (0.0, 1.0) if p.high == 1.0 else (p.value - 0.5 * max(abs(p.value), 1.0),
                                                      p.value + 0.5 * max(abs(p.value), 1.0))
        return np.linspace(max(low, p.low if np.isfinite(p.low) else low) + 1e-9,
                           min(high, p.high if np.isfinite(p.high) else high) - 1e-9, GRID)

    xs, ys = span(first), span(second)
    actions = compiled.problem.actions
    best = np.zeros((len(ys), len(xs)), dtype=int)
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            problem = with_parameter(with_parameter(compiled, first, x), second, y).problem
            best[i, j] = actions.index(engines.uninformed(problem)[0])
    fig = Figure(figsize=(6, 5))
    ax = fig.add_subplot()
    colours = ListedColormap(["#cfe0f5", "#f5e3c8", "#d5f0d0", "#f0d0e0"][: max(len(actions), 1)])
    ax.imshow(best, origin="lower", extent=(xs[0], xs[-1], ys[0], ys[-1]), aspect="auto", cmap=colours,
              vmin=0, vmax=max(len(actions) - 1, 1))
    ax.contour(xs, ys, best, levels=np.arange(len(actions)) + 0.5, colors="k", linewidths=1.0)
    for k, a in enumerate(actions):
        where = np.argwhere(best == k)
        if len(where):
            i, j = where[len(where) // 2]
            ax.text(xs[j], ys[i], a, ha="center", va="center", fontsize=10)
    ax.plot([first.value], [second.value], "k*", markersize=10, label="the task as given")
    ax.set_xlabel(first.name)
    ax.set_ylabel(second.name)
    ax.set_title("the best actuator action now (eq. 3.4)")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
