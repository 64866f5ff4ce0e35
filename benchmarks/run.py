"""EVSI of m candidate requests: the vectorised path beside pgmpy and pyAgrum.

For m binary reports about one binary state with two actuator actions, the time to
value every request (a) by sensorplan's vectorised path (``assess_all``), (b) by
per-candidate pgmpy queries (P(x) and P(z | x) by variable elimination), and (c) by
pyAgrum solving the influence diagram once per observation arc.  Every baseline is
measured in the same run; the table prints medians and ratios.

    python benchmarks/run.py [--repeat N]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import numpy as np

from sensorplan.influence import SensingProblem, SensoryAction, StateVariable, assess_all, to_influence_diagram
from sensorplan.influence import values
from sensorplan.influence.network import ChanceNetwork, ChanceVariable


def problem(m: int, seed: int = 0) -> SensingProblem:
    rng = np.random.default_rng(seed)
    z = StateVariable("z", ("open", "closed"), np.array([0.6, 0.4]))
    sensing = []
    for i in range(m):
        hit = rng.uniform(0.5, 0.99, size=2)
        likelihood = np.array([[hit[0], 1 - hit[1]], [1 - hit[0], hit[1]]])
        sensing.append(SensoryAction(f"m{i}", "z", ("yes", "no"), likelihood, (float(rng.uniform(1, 10)),)))
    return SensingProblem((z,), ("go", "abort"), {"z": np.array([[15.0, -30.0], [-15.0, 15.0]])},
                          tuple(sensing), 0.05)


def by_pgmpy(p: SensingProblem) -> list[float]:
    z = p.variables[0]
    u = p.utilities["z"]
    out = []
    for s in p.sensing:
        net = ChanceNetwork([ChanceVariable("z", z.states, (), z.prior),
                             ChanceVariable("x", s.reports, ("z",), s.likelihood)])
        p_x = net.query(["x"])
        informed = sum(p_x[j] * values.report_values(net.query(["z"], {"x": x})[None], u)[0]
                       for j, x in enumerate(s.reports))
        out.append(informed - values.eu_uninformed(z.prior, u))
    return out


def by_pyagrum(p: SensingProblem) -> list[float]:
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from support.pyagrum_bridge import pyagrum_meu

    base = pyagrum_meu(to_influence_diagram(p))
    return [pyagrum_meu(to_influence_diagram(p, [s.name])) - base for s in p.sensing]


def median_time(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {platform.processor() or 'cpu'}, Python {platform.python_version()}, "
          f"numpy {np.__version__}")
    try:
        import pyagrum  # noqa: F401
        have_pyagrum = True
    except ImportError:
        have_pyagrum = False
    header = f"{'m':>5} {'sensorplan':>12} {'pgmpy':>12} {'pyAgrum':>12} {'pgmpy/ours':>11} {'pyAgrum/ours':>13}"
    print(header)
    print("-" * len(header))
    for m in (1, 10, 100):
        p = problem(m)
        ours = [a.evsi for a in assess_all(p)]
        assert np.allclose(ours, by_pgmpy(p), atol=1e-12)
        t_ours = median_time(lambda: assess_all(p), max(args.repeat, 20))
        t_pgmpy = median_time(lambda: by_pgmpy(p), args.repeat if m < 100 else 1)
        t_agrum = median_time(lambda: by_pyagrum(p), args.repeat if m < 100 else 1) if have_pyagrum else float("nan")
        print(f"{m:>5} {t_ours * 1e6:>10.0f}us {t_pgmpy * 1e3:>10.1f}ms {t_agrum * 1e3:>10.1f}ms "
              f"{t_pgmpy / t_ours:>10.0f}x {t_agrum / t_ours:>12.0f}x")


if __name__ == "__main__":
    main()
