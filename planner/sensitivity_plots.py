"""Pictures of a sensitivity analysis: the EVSIs' tornado, and two-way decision regions (sec. 9.3)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from sensorplan.descriptions.compile import Compiled
from sensorplan.influence import engines

from sensorplan.influence.values import EVSI_TOLERANCE

from .sensitivity import Kind, Parameter, Sensitivity, with_parameter

#: Points per side of the two-way picture's grid (a picture, so a grid is fine).
GRID = 121


#: Parameters of these kinds cannot move an EVSI (eq. 4.2 has no cost and no Delta), so a tornado leaves
#: them out.
NO_EVSI_KINDS = (Kind.COST, Kind.DELTA)


def tornado(results: Sequence[Sensitivity], now: Mapping[str, float], path: str, shown: int = 12) -> None:
    """Write :func:`tornado_figure` to ``path``."""
    tornado_figure(results, now, shown).savefig(path, dpi=110)


def tornado_figure(results: Sequence[Sensitivity], now: Mapping[str, float], shown: int = 12):
    """One tornado per model: its EVSI at each parameter's -10 % and +10 %, the parameter that moves it most
    over the range on top.

    Each row's bars start at the model's EVSI ``now``, in the task as given, and go to its EVSI at -10 %
    (orange) and +10 % (blue); a black line spans its least and most over the range (:class:`Swing`), so
    a parameter that moves the EVSI most inside the range is ranked and drawn as it moves it, and ``*``
    marks it as not monotone.  Costs and Delta, which cannot move an EVSI, are left out, and so is every
    parameter that does not move a panel's EVSI; each panel says how many.  A panel whose EVSI is 0
    throughout is one line.
    """
    from matplotlib.figure import Figure

    models = sorted({m for r in results for m in r.evsi})
    movers = [r for r in results if r.parameter.kind not in NO_EVSI_KINDS]
    fixed = len(results) - len(movers)
    panels = []
    for model in models:
        base = now.get(model, 0.0)
        scale = max(1.0, abs(base), *(max(abs(r.swing[model].least), abs(r.swing[model].most))
                                      for r in movers if model in r.swing))
        rows = [r for r in movers if model in r.swing and r.swing[model].change(base) > EVSI_TOLERANCE * scale]
        rows.sort(key=lambda r: r.swing[model].change(base))
        panels.append((model, base, rows[-shown:], len(movers) - len(rows[-shown:])))
    heights = [0.9 if not rows else 0.34 * len(rows) + 1.5 for _, _, rows, _ in panels] or [1.0]
    fig = Figure(figsize=(9, sum(heights) + 0.4))
    grid = fig.add_gridspec(len(heights), 1, height_ratios=heights)
    for k, (model, base, rows, left_out) in enumerate(panels or [("(no requests)", 0.0, [], 0)]):
        ax = fig.add_subplot(grid[k])
        kinds = f"{fixed} costs and Delta (no EVSI depends on them)" if fixed else ""
        others = f"{left_out} that do not move it" if left_out else ""
        omitted = ", ".join(x for x in (kinds, others) if x)
        if not rows:
            ax.set_axis_off()
            zero = base == 0.0 and all(r.swing[model].most == 0.0 and r.swing[model].least == 0.0
                                       for r in movers if model in r.swing)
            text = (f"EVSI of {model} is 0 for every parameter over -10 % .. +10 %" if zero else
                    f"EVSI of {model} = {base:.4g}: no parameter moves it over -10 % .. +10 %")
            ax.text(0.0, 0.5, text + (f"\n(left out: {omitted})" if omitted else ""), fontsize=9, va="center",
                    ha="left", transform=ax.transAxes)
            continue
        for y, r in enumerate(rows):
            low, high = r.evsi[model]
            swing = r.swing[model]
            for value, colour, offset in ((low, "tab:orange", -0.2), (high, "tab:blue", 0.2)):
                ax.barh(y + offset, value - base, left=base, height=0.4, color=colour, alpha=0.85)
            ax.plot([swing.least, swing.most], [y, y], color="black", linewidth=1.2)
        labels = [r.parameter.name + ("" if r.swing[model].monotone else " *") for r in rows]
        ax.set_yticks(range(len(rows)), labels, fontsize=8)
        ax.axvline(base, color="k", linewidth=0.8)
        ax.set_title(f"EVSI of {model} (now {base:.4g}): each parameter at -10 % (orange) and +10 % (blue),\n"
                     "black: from its least to its most over the range", fontsize=8.5, loc="left")
        notes = ["* not monotone: the EVSI peaks or dips inside the range"] if not all(
            r.swing[model].monotone for r in rows) else []
        if omitted:
            notes.append(f"left out: {omitted}")
        ax.set_xlabel("\n".join(["EVSI", *notes]), fontsize=8)
    fig.tight_layout()
    return fig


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
