"""The chance part of an influence diagram, kept behind one adapter over pgmpy.

Everything in sensorplan that needs probabilistic inference asks a
:class:`ChanceNetwork`. It owns a pgmpy ``DiscreteBayesianNetwork`` (wrapped, not
subclassed) and answers the queries of chapter 3 -- P(z), P(x), P(z|x) -- through
pgmpy's ``VariableElimination`` with progress bars off.  Beside it sits the
vectorised numpy path (:meth:`ChanceNetwork.joint`), the product of the
conditional probability tables in one ``einsum``; the tests hold the two to 1e-12.

Decision variables may be parents of chance variables (the lotteries of chapter 2,
whose odds depend on the ticket bought).  For pgmpy they become root nodes with a
uniform table; evidence on such a root is the same as setting the decision,
because nothing upstream of a root can be changed by observing it.

Example
-------
>>> import numpy as np
>>> mood = ChanceVariable("mood", ("good", "bad"), (), np.array([0.7, 0.3]))
>>> loose = ChanceVariable("loose", ("happy", "angry"), ("mood",),
...                        np.array([[0.8, 0.1], [0.2, 0.9]]))
>>> net = ChanceNetwork([mood, loose])
>>> net.query(["loose"]).round(2).tolist()
[0.59, 0.41]
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .chance import ChanceVariable

with warnings.catch_warnings():
    # pgmpy announces future renames of modules we do not use when it is imported.
    warnings.simplefilter("ignore", FutureWarning)
    from pgmpy import config as _pgmpy_config
    from pgmpy.factors.discrete import TabularCPD
    from pgmpy.inference import VariableElimination
    from pgmpy.models import DiscreteBayesianNetwork

_pgmpy_config.set_show_progress(False)



class ChanceNetwork:
    """Chance variables in a pgmpy ``DiscreteBayesianNetwork``, queried by name.

    Parameters
    ----------
    variables:
        The chance variables; parents must be other chance variables or names in
        ``interventions``.
    interventions:
        Decision variables that chance variables depend on, as ``name -> actions``.
        They enter pgmpy as uniform roots and are always set by evidence.
    """

    def __init__(
        self,
        variables: Sequence[ChanceVariable],
        interventions: Mapping[str, Sequence[str]] | None = None,
    ) -> None:
        self._variables = {v.name: v for v in variables}
        if len(self._variables) != len(variables):
            raise ValueError("chance variable names must be unique")
        self._interventions = {k: tuple(v) for k, v in (interventions or {}).items()}
        clash = set(self._variables) & set(self._interventions)
        if clash:
            raise ValueError(f"names used both for chance and decision variables: {sorted(clash)}")
        for v in variables:
            for p in v.parents:
                expected = self.card(p) if p in self else None
                if expected is None:
                    raise ValueError(f"variable {v.name!r}: unknown parent {p!r}")
            if v.cpt.shape[1:] != tuple(self.card(p) for p in v.parents):
                raise ValueError(f"variable {v.name!r}: table axes do not match its parents' states")
        self._order = self._topological_order()
        self._model: DiscreteBayesianNetwork | None = None
        self._inference: VariableElimination | None = None

    # -- structure -----------------------------------------------------------------
    def __contains__(self, name: object) -> bool:
        return name in self._variables or name in self._interventions

    @property
    def variables(self) -> tuple[str, ...]:
        """Chance variable names in a topological order."""
        return self._order

    @property
    def interventions(self) -> tuple[str, ...]:
        """Decision variables that some chance variable depends on."""
        return tuple(self._interventions)

    def variable(self, name: str) -> ChanceVariable:
        return self._variables[name]

    def states(self, name: str) -> tuple[str, ...]:
        if name in self._interventions:
            return self._interventions[name]
        return self._variables[name].states

    def card(self, name: str) -> int:
        return len(self.states(name))

    def parents(self, name: str) -> tuple[str, ...]:
        return self._variables[name].parents if name in self._variables else ()

    def descendants(self, name: str) -> set[str]:
        """Chance variables reachable from ``name`` along arcs."""
        found: set[str] = set()
        frontier = [name]
        while frontier:
            here = frontier.pop()
            for v in self._variables.values():
                if here in v.parents and v.name not in found:
                    found.add(v.name)
                    frontier.append(v.name)
        return found

    def _topological_order(self) -> tuple[str, ...]:
        order: list[str] = []
        placed = set(self._interventions)
        pending = dict(self._variables)
        while pending:
            ready = [n for n, v in pending.items() if all(p in placed for p in v.parents)]
            if not ready:
                raise ValueError(f"the chance variables form a cycle among {sorted(pending)}")
            for n in ready:
                order.append(n)
                placed.add(n)
                del pending[n]
        return tuple(order)

    # -- pgmpy ---------------------------------------------------------------------
    def to_pgmpy(self) -> DiscreteBayesianNetwork:
        """The pgmpy network, built once and shared.

        Decisions that chance variables depend on enter as uniform roots; the rest
        of the decisions stay out, so the network is the diagram's chance part.
        """
        if self._model is None:
            model = DiscreteBayesianNetwork()
            used = self._used_interventions()
            model.add_nodes_from([*used, *self._order])
            cpds = []
            for name, actions in used.items():
                cpds.append(
                    TabularCPD(
                        name,
                        len(actions),
                        np.full((len(actions), 1), 1.0 / len(actions)),
                        state_names={name: list(actions)},
                    )
                )
            for name in self._order:
                v = self._variables[name]
                model.add_edges_from((p, name) for p in v.parents)
                cpds.append(
                    TabularCPD(
                        name,
                        v.card,
                        v.cpt.reshape(v.card, -1),
                        evidence=list(v.parents) or None,
                        evidence_card=[self.card(p) for p in v.parents] or None,
                        state_names={n: list(self.states(n)) for n in (name, *v.parents)},
                    )
                )
            model.add_cpds(*cpds)
            model.check_model()
            self._model = model
        return self._model

    def _used_interventions(self) -> dict[str, tuple[str, ...]]:
        """The decisions some chance variable depends on (the others stay out of pgmpy)."""
        parents = {p for v in self._variables.values() for p in v.parents}
        return {k: v for k, v in self._interventions.items() if k in parents}

    def query(
        self, variables: Sequence[str], evidence: Mapping[str, str] | None = None
    ) -> np.ndarray:
        """P(variables | evidence) by pgmpy's variable elimination.

        The result has one axis per requested variable, in the order asked.
        Evidence maps variable names (decisions included) to state names.
        Raises ``ValueError`` when the evidence has probability zero.
        """
        variables = list(variables)
        evidence = dict(evidence or {})
        for name, state in evidence.items():
            if state not in self.states(name):
                raise ValueError(f"{state!r} is not a state of {name!r}")
        used = self._used_interventions()
        evidence = {k: v for k, v in evidence.items() if k in self._variables or k in used}
        if self._inference is None:
            self._inference = VariableElimination(self.to_pgmpy())
        with np.errstate(invalid="raise", divide="raise"):
            try:
                factor = self._inference.query(
                    variables, evidence=evidence or None, joint=True, show_progress=False
                )
            except FloatingPointError as exc:
                raise ValueError(f"the evidence {evidence} has probability zero") from exc
        values = np.transpose(factor.values, [factor.variables.index(v) for v in variables])
        if not np.all(np.isfinite(values)) or self._impossible(evidence):
            raise ValueError(f"the evidence {evidence} has probability zero")
        # pgmpy orders states as given in state_names; map explicitly all the same.
        for axis, name in enumerate(variables):
            names = list(factor.state_names[name])
            if names != list(self.states(name)):
                values = np.take(values, [names.index(s) for s in self.states(name)], axis=axis)
        return values

    def _impossible(self, evidence: Mapping[str, str]) -> bool:
        """Whether the chance part of ``evidence`` has probability zero given the rest.

        pgmpy answers such queries from the tables below the evidence as if it
        were possible; a conditional on an impossible event is undefined, so we
        refuse it.
        """
        observed = [n for n in evidence if n in self._variables]
        if not observed:
            return False
        settings = {n: s for n, s in evidence.items() if n in self._interventions}
        assert self._inference is not None, "the pgmpy inference is made when the network is"
        factor = self._inference.query(observed, evidence=settings or None, joint=True, show_progress=False)
        index = tuple(list(factor.state_names[n]).index(evidence[n]) for n in factor.variables)
        return not factor.values[index] > 0

    # -- the vectorised numpy path -------------------------------------------------
    def joint(self) -> np.ndarray:
        """P(all chance variables | decisions) as one array, by numpy alone.

        Axes: first the decisions in :attr:`interventions` order, then the chance
        variables in :attr:`variables` order.  Each slice over the decision axes is
        a normalised joint distribution.
        """
        names = [*self._interventions, *self._order]
        axis = {n: i for i, n in enumerate(names)}
        shape = tuple(self.card(n) for n in names)
        if not self._order:
            return np.ones(shape)
        operands: list[Any] = []  # einsum's interleaved form: table, axes, table, axes, ...
        used: set[int] = set()
        for name in self._order:
            v = self._variables[name]
            subscripts = [axis[name], *(axis[p] for p in v.parents)]
            used.update(subscripts)
            operands += [v.cpt, subscripts]
        out_axes = [i for i in range(len(names)) if i in used]
        out = np.einsum(*operands, out_axes, optimize="greedy")
        # A decision that no chance variable depends on still gets its axis.
        out = out.reshape(tuple(shape[i] if i in used else 1 for i in range(len(names))))
        return np.broadcast_to(out, shape).copy()
