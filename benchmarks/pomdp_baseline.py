"""A sensing problem as a POMDP for pomdp_py, the peer baseline of ``lookahead`` (benchmarks only).

State: the world's joint state, the requests used, and whether the task has acted.
Actions: sense with one request (at most once: a second use reports nothing and
still costs) or take an actuator action (the task then ends).  Rewards: -Delta * C
for sensing, U(a, z) for acting.  Observations: the request's report, or nothing.
The state counts the sensing steps, and sensing past K of them is forbidden by a
reward no plan can afford, so that, as in ``sensorplan.influence.lookahead``, a
plan must act in the end.  With no discount and a horizon of K + 1 steps its value
is the objective of ``lookahead``.
"""

from __future__ import annotations

import itertools
import random
import time

import numpy as np
import pomdp_py

from sensorplan.influence import SensingProblem


class _State(pomdp_py.State):
    """``fresh``: the last action was a request's first use (only that one reports)."""

    def __init__(self, z: tuple[int, ...], used: frozenset, done: bool, fresh: bool = False, steps: int = 0) -> None:
        self.z, self.used, self.done, self.fresh, self.steps = z, used, done, fresh, steps

    def key(self) -> tuple:
        return (self.z, self.used, self.done, self.fresh, self.steps)

    def __hash__(self) -> int:
        return hash(self.key())

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _State) and self.key() == other.key()


class _Action(pomdp_py.Action):
    def __init__(self, kind: str, index: int) -> None:
        self.kind, self.index = kind, index

    def __hash__(self) -> int:
        return hash((self.kind, self.index))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _Action) and (self.kind, self.index) == (other.kind, other.index)


class _Observation(pomdp_py.Observation):
    def __init__(self, request: int, report: int) -> None:
        self.request, self.report = request, report

    def __hash__(self) -> int:
        return hash((self.request, self.report))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _Observation) and (self.request, self.report) == (other.request, other.report)


NOTHING = _Observation(-1, -1)


class SensingPOMDP:
    """The explicit and generative models of one sensing problem."""

    #: The reward of sensing past the horizon: more than any plan can gain.
    FORBIDDEN = -1e9

    def __init__(self, problem: SensingProblem, horizon: int) -> None:
        self.p = problem
        self.horizon = horizon
        self.index = {v.name: i for i, v in enumerate(problem.variables)}
        self.zs = list(itertools.product(*(range(len(v.states)) for v in problem.variables)))
        m = len(problem.sensing)
        self.S = [_State(z, frozenset(u), d, f, n) for z in self.zs for k in range(m + 1)
                  for u in itertools.combinations(range(m), k) for d in (False, True) for f in (False, True)
                  for n in range(horizon + 2)]
        self.A = [_Action("sense", r) for r in range(m)] + [_Action("act", a) for a in range(len(problem.actions))]
        self.Z = [NOTHING] + [_Observation(r, x) for r, s in enumerate(problem.sensing) for x in range(len(s.reports))]
        self.costs = [problem.action_cost(s) for s in problem.sensing]
        me = self

        class T(pomdp_py.TransitionModel):
            def probability(self, next_state, state, action):
                return 1.0 if next_state == me.step(state, action) else 0.0

            def sample(self, state, action):
                return me.step(state, action)

            def get_all_states(self):
                return me.S

        class O(pomdp_py.ObservationModel):
            def probability(self, observation, next_state, action):
                return me.likelihood(observation, next_state, action)

            def sample(self, next_state, action):
                if action.kind != "sense" or next_state.done or not next_state.fresh:
                    return NOTHING
                s = me.p.sensing[action.index]
                column = s.likelihood[:, next_state.z[me.index[s.variables[0]]]]
                return _Observation(action.index, int(np.searchsorted(np.cumsum(column), random.random())))

            def get_all_observations(self):
                return me.Z

        class R(pomdp_py.RewardModel):
            def sample(self, state, action, next_state):
                return me.reward(state, action)

        class Policy(pomdp_py.RolloutPolicy):
            def sample(self, state):
                return random.choice(me.A)

            def rollout(self, state, history=None):
                return random.choice(me.A)

            def get_all_actions(self, state=None, history=None):
                return me.A

        self.T, self.O, self.R, self.policy = T(), O(), R(), Policy()

    def step(self, state: _State, action: _Action) -> _State:
        if state.done:
            return state
        if action.kind == "act":
            return _State(state.z, state.used, True, False, state.steps)
        return _State(state.z, state.used | {action.index}, False, action.index not in state.used,
                      min(state.steps + 1, self.horizon + 1))

    def likelihood(self, observation: _Observation, next_state: _State, action: _Action) -> float:
        if action.kind != "sense" or next_state.done or not next_state.fresh:
            return 1.0 if observation == NOTHING else 0.0
        if observation.request != action.index:
            return 0.0
        s = self.p.sensing[action.index]
        return float(s.likelihood[observation.report, next_state.z[self.index[s.variables[0]]]])

    def reward(self, state: _State, action: _Action) -> float:
        if state.done:
            return 0.0
        if action.kind == "act":
            return float(sum(self.p.utilities[v.name][action.index, state.z[i]] for i, v in enumerate(self.p.variables)))
        if state.steps >= self.horizon:
            return self.FORBIDDEN
        return -self.p.delta * self.costs[action.index]

    def prior(self) -> dict:
        return {_State(z, frozenset(), False): float(np.prod([v.prior[k] for v, k in zip(self.p.variables, z)]))
                for z in self.zs}


def exact_value(problem: SensingProblem, horizon: int) -> tuple[float, float]:
    """pomdp_py's exact ``value()`` search to ``horizon`` requests: (value, seconds)."""
    model = SensingPOMDP(problem, horizon)
    start = time.perf_counter()
    belief = {s: 0.0 for s in model.S} | model.prior()  # its belief update ranges over the belief's states
    v = pomdp_py.value(pomdp_py.Histogram(belief), model.S, model.A, model.Z, model.T, model.O, model.R, 1.0,
                       horizon=horizon + 1)
    return float(v), time.perf_counter() - start


def pomcp_value(problem: SensingProblem, horizon: int, sims: int, episodes: int, seed: int = 0) -> tuple[float, float]:
    """The mean objective POMCP reaches at ``sims`` simulations per decision, and its seconds per decision."""
    random.seed(seed)
    model = SensingPOMDP(problem, horizon)
    prior = model.prior()
    states, weights = list(prior), list(prior.values())
    total, decisions, seconds = 0.0, 0, 0.0
    for _ in range(episodes):
        truth = random.choices(states, weights)[0]
        particles = pomdp_py.Particles(random.choices(states, weights, k=2000))
        agent = pomdp_py.Agent(particles, model.policy, model.T, model.O, model.R)
        planner = pomdp_py.POMCP(max_depth=horizon + 1, discount_factor=1.0, num_sims=sims,
                                 exploration_const=max(1.0, float(np.max([np.abs(u).max() for u in
                                                                         problem.utilities.values()]))),
                                 rollout_policy=model.policy, show_progress=False)
        for _ in range(horizon + 1):
            start = time.perf_counter()
            action = planner.plan(agent)
            seconds += time.perf_counter() - start
            decisions += 1
            total += model.reward(truth, action)
            after = model.step(truth, action)
            observation = model.O.sample(after, action)
            truth = after
            if truth.done:
                break
            agent.update_history(action, observation)
            planner.update(agent, action, observation)
    return total / episodes, seconds / max(decisions, 1)
