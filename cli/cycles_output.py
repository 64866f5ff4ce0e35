"""A run of a task as text, as ``run`` and ``door`` print it: the motions, the planner's cycles, the ending and the score."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import IO, TYPE_CHECKING

from .output import format_table

if TYPE_CHECKING:
    from sensorplan.planner.control import Cycle, TaskResult
    from sensorplan.sim.task_episode import TaskRun

#: What the cycle tables' columns mean, printed under them.
LEGEND = """\
legend: cost is C(A_i), the seconds asked for through each sensor's cost function (eq. 4.4); EVSI is
the request's value in the semantics asked for (eq. 4.2); ratio = EVSI / cost, and > or <= compares it
with Delta, the minimum rate of return that acting now is scored at in the ratio criterion (eq. 4.3), not
the expected utility of acting now. A request is granted when its ratio beats Delta and its sensors have free
tokens, best ratio first; "running" marks a granted request re-valued at its remaining time (sec. 5.4).
"""


def write_cycles(out: IO[str], cycles: Sequence["Cycle"], state: Callable[["Cycle"], str]) -> None:
    """Each cycle: its time, Delta, ``state(cycle)``, the beliefs, every request's row and the reports; then
    the legend."""
    for c in cycles:
        beliefs = ", ".join(f"P({z})={p:.3g}" for z, p in c.beliefs.items())
        shown = state(c)
        out.write(f"\ncycle {c.index}  t = {c.t:.2f} s  Delta = {c.delta:g}  {shown + '  ' if shown else ''}"
                  f"engine {c.engine}\n  beliefs: {beliefs}\n")
        rows = [(e.module or "", e.request.model, "+".join(f"{s}={t:g}" for s, t in e.request.times.items()),
                 *((f"{e.cost:g}", f"{e.evsi:.4g}", f"{e.ratio:.4g}", ">" if e.ratio > c.delta else "<=")
                   if e.ratio is not None and e.cost is not None and e.evsi is not None else ("", "", "", "")),
                 ("yes" if e.granted else f"no ({e.reason})") + (" (running)" if e.running else ""))
                for e in c.evaluations]
        if rows:
            table = format_table(("module", "model", "sensors", "cost", "EVSI", "ratio", "", "granted"), rows,
                                 right=(3, 4, 5))
            out.write("".join(f"  {line}\n" for line in table.splitlines()))
        else:
            out.write("  no requests\n")
        for r in c.reports:
            after = ", ".join(f"P({z})={p:.3g}" for z, p in r.beliefs.items())
            change = f"; state {r.changes}" if r.changes else ""
            out.write(f"  -> {r.module} reports {r.report}{change}: {after}\n")
    out.write(f"\n{LEGEND}")


def write_ending(out: IO[str], result: "TaskResult") -> None:
    """Why the task stopped sensing, and the actuator action with every action's EU."""
    from sensorplan.planner.control import TaskEnd

    eu = ", ".join(f"EU({a})={v:.4g}" for a, v in result.action_values.items())
    why = {TaskEnd.A0: "acting now beats every request", TaskEnd.TIME_LIMIT: "the task's time limit is up",
           TaskEnd.CYCLE: "the same grants came round again (cycle)"}[result.end]
    out.write(f"\n{why}: {result.actuator_action} ({eu})\n")


def write_run(out: IO[str], run: "TaskRun", state: Callable[["Cycle"], str]) -> None:
    """A whole run: the world's motions, every cycle, the ending, the actions and their cost, the truth, the
    utility realised beside the clairvoyant's, and the task state machine's path when the world has one.  A
    machine that planned more than once (a corridor's doors) is written plan by plan, each after the motions
    that led to it, and then summed up."""
    motions = run.log.of("motion")
    plans = run.plans or (run,)
    shown = 0
    for k, plan in enumerate(plans, 1):
        if len(plans) > 1:
            out.write(f"\n=== plan {k} of {len(plans)} ===\n")
        begins = plan.result.cycles[0].t if plan.result.cycles else float("inf")
        while shown < len(motions) and (motions[shown]["t"] <= begins or k == len(plans)):
            m = motions[shown]
            out.write(f"{m['task']}: {m['distance']:g} m driven, uncertainty now {m['uncertainty']:.3g} m\n")
            shown += 1
        _write_plan(out, plan, state)
    if len(plans) > 1:
        right = sum(p.right for p in plans)
        worth = sum(p.utility - p.delta * p.sensing_cost for p in plans)
        time = sum(p.result.sensing_time for p in plans)
        out.write(f"\n{len(plans)} plans: the clairvoyant's action in {right}; sensing time {time:.2f} s; "
                  f"utility less Delta x cost, summed: {worth:.6g}\n")
    if run.exit != "done" or len(run.tec_path) != 1:
        steps = ", ".join(f"{s} -> {e}" for s, e in run.tec_path)
        out.write(f"task state machine: {steps}; ended in {run.exit}\n")


def _write_plan(out: IO[str], run: "TaskRun", state: Callable[["Cycle"], str]) -> None:
    """One plan: its cycles, its ending, the actions and their cost, the truth and the utility realised."""
    from sensorplan.descriptions.variables import qualified

    result = run.result
    write_cycles(out, result.cycles, state)
    write_ending(out, result)
    out.write(f"actions: {', '.join(result.actions) or 'none'}; sensing time {result.sensing_time:.2f} s, "
              f"cost {run.sensing_cost:g}\n")
    out.write(f"truth: {', '.join(qualified(v, s) for v, s in run.truth.states.items())}\n")
    out.write(f"utility realised: U({result.actuator_action}) = {run.utility:.6g}; less Delta x cost: "
              f"{run.utility - run.delta * run.sensing_cost:.6g}\n")
    out.write(f"clairvoyant: {run.clairvoyant_action}, U = {run.clairvoyant_utility:.6g} ("
              + ("the action taken is as good" if run.right else "better than the action taken") + ")\n")
