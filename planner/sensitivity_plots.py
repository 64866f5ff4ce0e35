"""Pictures of a sensitivity analysis: the EVSIs' tornado, and two-way decision regions (sec. 9.3)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from sensorplan.descriptions.compile import Compiled
from sensorplan.influence import engines
from sensorplan.influence.engines import Engine

from sensorplan.influence.values import EVSI_TOLERANCE

from .sensitivity import NO_EVSI_KINDS, Parameter, Sensitivity, best_action_intervals, with_parameter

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


def _span(p: Parameter) -> tuple[float, float]:
    """The range a two-way picture shows of ``p``: +-50 % of its value (at least +-0.5), within its domain;
    a probability's whole [0, 1]."""
    low, high = (0.0, 1.0) if p.high == 1.0 else (p.value - 0.5 * max(abs(p.value), 1.0),
                                                  p.value + 0.5 * max(abs(p.value), 1.0))
    return (max(low, p.low) if np.isfinite(p.low) else low), (min(high, p.high) if np.isfinite(p.high) else high)


def regions(compiled: Compiled, first: Parameter, second: Parameter,
            engine: "str | Engine" = "auto") -> dict[str, list[np.ndarray]]:
    """Each actuator action's regions of being best now, over ``first`` (x) and ``second`` (y), as polygons
    (arrays of (x, y) vertices).

    In each of :data:`COLUMNS` columns of x the action's interval of y is exact
    (:func:`~.sensitivity.best_action_intervals`); an action is best over one interval of a column at most
    (the upper envelope of lines), so its columns in a row make one polygon: along its lower ends and back
    along its upper ends, closed beside its first and last column at the border there nearest it.
    """
    x_low, x_high = _span(first)
    y_low, y_high = _span(second)
    xs = np.linspace(x_low, x_high, COLUMNS)
    solved = [best_action_intervals(with_parameter(compiled, first, float(x)), second, y_low, y_high, engine)
              for x in xs]
    columns = [{action: (a, b) for a, b, action in column} for column in solved]
    edges = [[a for a, _, _ in column] + [y_high] for column in solved]

    def pinch(k: int, interval: tuple[float, float]) -> list[tuple[float, float]]:
        """Where a region that ends beside column ``k`` closes: the border of column ``k`` nearest it."""
        if not 0 <= k < len(xs):
            return []
        middle = interval[0] / 2 + interval[1] / 2
        return [(xs[k], min(edges[k], key=lambda y: abs(y - middle)))]

    out: dict[str, list[np.ndarray]] = {}
    for action in compiled.problem.actions:
        run: list[int] = []
        for j in range(len(xs) + 1):
            if j < len(xs) and action in columns[j]:
                run.append(j)
                continue
            if run:
                first_k, last_k = run[0], run[-1]
                lower = [*pinch(first_k - 1, columns[first_k][action]), *((xs[k], columns[k][action][0]) for k in run),
                         *pinch(last_k + 1, columns[last_k][action])]
                upper = [(xs[k], columns[k][action][1]) for k in reversed(run)]
                out.setdefault(action, []).append(np.array(lower + upper))
                run = []
    return out


#: Columns of x in which a two-way picture's regions are solved exactly along y.
COLUMNS = 201


def two_way(compiled: Compiled, first: Parameter, second: Parameter, path: str) -> None:
    """The best actuator action now over two parameters, each over +-50 % (or its domain), as vector regions
    (:func:`regions`), each labelled with its action."""
    two_way_figure(compiled, first, second).savefig(path, dpi=110)


def two_way_figure(compiled: Compiled, first: Parameter, second: Parameter):
    """The figure of :func:`two_way`."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon

    fig = Figure(figsize=(6.5, 5))
    ax = fig.add_subplot()
    colours = ["#cfe0f5", "#f5e3c8", "#d5f0d0", "#f0d0e0", "#e8e8b0", "#d8d0f0"]
    actions = compiled.problem.actions
    for action, shapes in regions(compiled, first, second).items():
        colour = colours[actions.index(action) % len(colours)]
        for shape in shapes:
            ax.add_patch(Polygon(shape, closed=True, facecolor=colour, edgecolor="black", linewidth=1.0,
                                 gid=f"region:{action}"))
            middle = shape[len(shape) // 4]  # a lower vertex a quarter of the way along the run
            top = shape[len(shape) - 1 - len(shape) // 4]
            ax.text(float(middle[0]), float(middle[1] / 2 + top[1] / 2), action, ha="center", va="center",
                    fontsize=10, gid="label")
    x_low, x_high = _span(first)
    y_low, y_high = _span(second)
    ax.set_xlim(x_low, x_high)
    ax.set_ylim(y_low, y_high)
    ax.plot([first.value], [second.value], "k*", markersize=10, label="the task as given")
    ax.set_xlabel(first.name)
    ax.set_ylabel(second.name)
    ax.set_title("the best actuator action now (eq. 3.4); borders solved exactly", fontsize=10)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig
