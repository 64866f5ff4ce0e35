"""The hand rules of a rule-based planner for the door (ch. 8): the pinger if close; else the beta estimator;
else the finder.

The paper grants that with its three modules "the planning could also have been
performed with, e.g., a rule based planner".  These are the obvious rules, written
down so that the claim is measured rather than argued:

1. The pinger, when it can ping (its beam clears the posts, as the module itself
   judges from the belief): ``shut`` aborts.
2. Else, or after the pinger's ``up``, the beta estimator, when the position is
   good enough for its stripe (the uncertainty within table C.1's 20 cm): its
   report decides, ``shut`` aborts and ``up`` goes.
3. Else the finder, once: ``pos_ok`` fixes the position and the rules start again,
   ``pos_bad`` aborts.

When no rule is left (the finder has run and the position is still too poor), the
robot aborts.  Each module runs alone, for the time it asks for, and answers the
rules' message after the latency it answers the planner's with
(:data:`~sensorplan.sim.asking.LATENCY`), so that the two are timed alike; no value
of information is computed.  The rules know only the paper's three modules: a bag
module is never used by them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from sensorplan.planner.clock import Clock
from sensorplan.planner.control import TaskEnd, TaskResult
from sensorplan.planner.modules import PurposiveModule

from ..asking import LATENCY, AskingModule

#: The beta estimator's stripe sees the door within this positional uncertainty (table C.1, metres).
GOOD_POSITION = 0.20


class RulePlanner:
    """The hand rules in place of the planner for one plan: made as :class:`~sensorplan.planner.control.TaskControl`
    is, run by :meth:`run` to the same :class:`~sensorplan.planner.control.TaskResult` (no cycles: nothing is
    valued)."""

    def __init__(self, descriptions: Any, task: str, modules: Sequence[PurposiveModule], world: Any, clock: Clock,
                 *_: object) -> None:
        self.task = task
        self.world = world
        self.clock = clock
        self.modules = {m.name: m for m in modules if isinstance(m, AskingModule)}

    async def _use(self, name: str, actions: list[str]) -> str:
        module = self.modules[name]
        await self.clock.sleep(LATENCY)
        report, changes = module.work()
        await self.clock.sleep(module.facts.duration)
        self.world.apply(changes)
        actions.append(name)
        return report

    async def run(self) -> TaskResult:
        actions: list[str] = []
        started = self.clock.now()
        action = None
        while action is None:
            left = [n for n in ("pinger", "beta_est", "finder") if n in self.modules and n not in actions]
            good = self.world.variables()["uncertainty"] <= GOOD_POSITION
            if "pinger" in left and self.modules["pinger"].wants_sensors():
                action = "abort" if await self._use("pinger", actions) == "shut" else None
            elif "beta_est" in left and good:
                action = "abort" if await self._use("beta_est", actions) == "shut" else "go"
            elif "finder" in left:
                action = "abort" if await self._use("finder", actions) == "pos_bad" else None
            else:
                action = "abort"
        return TaskResult(self.task, action, {}, [], actions, self.clock.now() - started, TaskEnd.A0)
