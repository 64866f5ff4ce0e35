"""sensorplan's speed beside baselines measured in the same run.

    python benchmarks/run.py [--quick] [--repeat N]

Three tables, medians of repeated runs:

1. planning cycle: m requests with n reports about one variable of q states, two
   actions.  "cycle" is the whole cycle from a state change to decided grants
   (re-evaluating every state-dependent table and utility from the descriptions,
   EVSI of every request, ranking, token-constrained grants); "EVSI+rank" is the
   valuation and grant step alone.  Baselines: the direct numpy formula on the
   same arrays (EVSI of all m and an argsort), pyAgrum solving the influence
   diagram once without and once with each observation arc, and per-candidate
   pgmpy queries of P(x) and P(z | x).  pyAgrum comes with the test extra; without
   it its column is left out.
2. descriptions: parse, validate and compile a generated set of 1000 module models,
   beside reading the same files and parsing every quoted expression with
   Python's own ``ast``.
3. door episodes: wall time of a door episode, in the model world and in the
   pybullet world, against the simulated time it covers.

and more sections (``--section NAME``): start-up, hostile sizes, the general
solver, the lookahead, pomdp_py, the planning cycle on a task whose variables
form a network, with either engine (``network``), a model-world study of any
task (``task-study``), every node of the bnlearn networks valued as an
observation beside pyAgrum (``bnlearn``), and learning from a million study rows
(``learn``).
"""

from __future__ import annotations

import argparse
import asyncio
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))

from generate import generate, generate_network  # noqa: E402

from sensorplan.descriptions.compile import State, TaskCompiler, compile_task  # noqa: E402
from sensorplan.descriptions.loader import load, load_library  # noqa: E402
from sensorplan.descriptions.model import Request  # noqa: E402
from sensorplan.influence import to_influence_diagram, values  # noqa: E402
from sensorplan.influence.network import ChanceNetwork, ChanceVariable  # noqa: E402
from sensorplan.influence.engines import valuation  # noqa: E402
from sensorplan.planner.grants import allocate  # noqa: E402

TOKENS = {"s0": 3, "s1": 2}


def median_time(fn, repeat: int, inner: int = 1) -> float:
    """Median seconds of ``fn()`` over ``repeat`` timings of ``inner`` calls each."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(inner):
            fn()
        times.append((time.perf_counter() - start) / inner)
    return statistics.median(times)


def steady_time(fn, repeat: int, least: float = 0.02, warm: float = 0.2) -> float:
    """Median seconds of ``fn()``, each timing of enough calls to last ``least`` seconds, after calls for
    ``warm`` seconds: one call of a sub-millisecond function is timed mostly by cold caches and the clock,
    and the first tenths of a second of a loop run slow while the processor's clock rises."""
    start = time.perf_counter()
    fn()
    once = time.perf_counter() - start
    while time.perf_counter() - start < warm:
        fn()
    return median_time(fn, repeat, max(1, int(least / max(once, 1e-9))))


def machine() -> str:
    cpus = os.cpu_count()
    return (f"{platform.machine()} {platform.processor() or ''} {cpus} cpus, Python {platform.python_version()}, "
            f"numpy {np.__version__}").replace("  ", " ")


def _grant(compiled, sensors):
    """The EVSI+rank step: every request valued (on the tables the compiler stacked) and the grants decided."""
    v = valuation(compiled.problem, batches=compiled.batches)
    return allocate(v.ratio, sensors, TOKENS, compiled.problem.delta)


def pgmpy_evsi(problem) -> list[float]:
    """EVSI of each request from pgmpy queries of P(x) and P(z | x)."""
    var = problem.variables[0]
    u = problem.utilities[var.name]
    out = []
    for s in problem.sensing:
        net = ChanceNetwork([ChanceVariable("z", var.states, (), var.prior),
                             ChanceVariable("x", s.reports, ("z",), s.likelihood)])
        p_x = net.query(["x"])
        informed = 0.0
        for j, x in enumerate(s.reports):
            if p_x[j] > 0:
                informed += p_x[j] * values.report_values(net.query(["z"], {"x": x})[None], u)[0]
        out.append(informed - values.eu_uninformed(var.prior, u))
    return out


def pyagrum_evsi(problem) -> list[float]:
    from support.pyagrum_bridge import pyagrum_meu

    base = pyagrum_meu(to_influence_diagram(problem))
    return [pyagrum_meu(to_influence_diagram(problem, [s.name])) - base for s in problem.sensing]


def planning_cycle(repeat: int, quick: bool) -> None:
    try:
        import pyagrum  # noqa: F401
        have_pyagrum = True
    except ImportError:
        have_pyagrum = False
    print("\n1. planning cycle (median per cycle; ratios are baseline / ours)")
    header = (f"{'m':>5} {'n':>2} {'q':>2} {'cycle':>10} {'EVSI+rank':>10} {'numpy':>10} {'rank/numpy':>10} "
              f"{'pgmpy':>10} {'pgmpy/cyc':>10} {'pyAgrum':>10} {'pyAgrum/cyc':>11}")
    print(header)
    print("-" * len(header))
    sizes = [1, 10, 100] if quick else [1, 10, 100, 1000]
    for q in (2, 8):
        for n in (2, 4):
            for m in sizes:
                with tempfile.TemporaryDirectory() as folder:
                    d = load(generate(Path(folder), m, n, q))
                requests = [Request(f"m{i}", {"s0": 1.0 + i % 5}) for i in range(m)]
                level = iter(np.linspace(0.0, 0.9, 10_000_000))

                sensors = [r.sensors for r in requests]

                compiler = TaskCompiler(d, "t")  # the planner keeps one per task, across its cycles

                def cycle():
                    _grant(compiler.compile(State({"level": float(next(level))}), requests), sensors)

                compiled = compile_task(d, "t", State({"level": 0.3}), requests)
                problem = compiled.problem
                inner = max(1, 2000 // m)
                t_cycle = median_time(cycle, repeat, inner)
                t_rank = median_time(lambda: _grant(compiled, sensors), repeat, inner)
                prior = problem.variables[0].prior
                stacked = np.stack([s.likelihood for s in problem.sensing])
                utility = problem.utilities[problem.variables[0].name]
                costs = np.array([problem.action_cost(s) for s in problem.sensing])

                def direct():
                    np.argsort(-(values.evsi_batch(prior, stacked, utility) / costs))

                t_direct = median_time(direct, repeat, inner)
                ours = valuation(problem).evsi
                line = (f"{m:>5} {n:>2} {q:>2} {t_cycle * 1e6:>8.0f}us {t_rank * 1e6:>8.0f}us "
                        f"{t_direct * 1e6:>8.0f}us {t_rank / t_direct:>9.1f}x")
                if m <= 100:
                    assert np.allclose(ours, pgmpy_evsi(problem), atol=1e-9)
                    t_pgmpy = median_time(lambda: pgmpy_evsi(problem), 1 if m == 100 else repeat)
                    line += f" {t_pgmpy * 1e3:>8.1f}ms {t_pgmpy / t_cycle:>9.0f}x"
                else:
                    line += f" {'-':>10} {'-':>10}"
                if have_pyagrum and m <= 100 and n == 2 and q == 2:
                    assert np.allclose(ours, pyagrum_evsi(problem), atol=1e-9)
                    t_agrum = median_time(lambda: pyagrum_evsi(problem), 1 if m == 100 else repeat)
                    line += f" {t_agrum * 1e3:>8.1f}ms {t_agrum / t_cycle:>10.0f}x"
                print(line, flush=True)
    if not have_pyagrum:
        print("(pyAgrum is not installed: pip install -e '.[test]' adds its column)")


def descriptions(repeat: int) -> None:
    import ast

    print("\n2. descriptions: parse + validate + compile of 1000 module models")
    with tempfile.TemporaryDirectory() as folder:
        paths = generate(Path(folder), 1000)
        requests = [Request(f"m{i}", {"s0": 1.0}) for i in range(1000)]

        def ours():
            d = load(paths)
            compile_task(d, "t", State({"level": 0.3}), requests)

        def baseline():
            for p in paths:
                for piece in p.read_text().split('"')[1::2]:
                    try:
                        ast.parse(piece, mode="eval")
                    except SyntaxError:
                        pass

        t_ours = median_time(ours, max(1, repeat // 2))
        t_base = median_time(baseline, repeat)
    print(f"   sensorplan: {t_ours * 1e3:.0f} ms (target < 1000 ms); reading the files and ast-parsing every "
          f"quoted string: {t_base * 1e3:.0f} ms; ratio {t_ours / t_base:.1f}x")


def door_episode(repeat: int) -> None:
    from sensorplan.descriptions.loader import load_library
    from sensorplan.sim.door import UNCERTAINTY
    from sensorplan.sim.door import door_episode as episode

    print("\n3. door episodes: simulated seconds per wall-clock second (target for the pybullet world: 200x)")
    d = load_library("door")
    for world in ("model", "sim"):
        for beta, level in ((90, "medium"), (45, "large"), (5, "small")):
            result = {}

            def run():
                result["e"] = asyncio.run(episode(beta, UNCERTAINTY[level], world, descriptions=d))

            wall = median_time(run, repeat if world == "model" else max(1, repeat // 2))
            simulated = result["e"].result.sensing_time + 10.0  # + the 10 s drive to the door
            print(f"   {world:<5} beta {beta:>2}, {level:<6}: {simulated:7.1f} s simulated in {wall * 1e3:7.1f} ms "
                  f"wall: {simulated / wall:,.0f}x faster than real time")


def start_up(repeat: int) -> None:
    """Whole processes, beside ``python -c pass`` measured in the same run.

    As installed: with bytecode cached, as ``pip install`` leaves it, even where the
    environment sets ``PYTHONDONTWRITEBYTECODE`` (each command is run once first).
    """
    import subprocess

    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}

    library = HERE.parent / "descriptions" / "library"
    door = [str(p) for p in sorted((library / "door").glob("*.desc"))]
    lottery = [str(p) for p in sorted((library / "lottery").glob("*.desc"))]
    cli = [sys.executable, "-m", "sensorplan.cli"]
    commands = {
        "python -c pass": ([sys.executable, "-c", "pass"], None),
        "sensorplan --help": ([*cli, "--help"], 0.5),
        "sensorplan check (door library)": ([*cli, "check", *door], 1.0),
        "sensorplan voi (lottery)": ([*cli, "voi", *lottery, "--task", "lottery"], 1.0),
        "sensorplan door --beta 90 --uncertainty medium": ([*cli, "door", "--beta", "90", "--uncertainty", "medium"],
                                                           1.5),
        "sensorplan run (lottery, one episode)": ([*cli, "run", *lottery, "--task", "lottery"], 0.5),
    }
    print("\n4. start-up: whole processes (limits for a quiet 2-core machine)")
    base = None
    for name, (argv, limit) in commands.items():
        subprocess.run(argv, capture_output=True, check=True, env=env)
        wall = median_time(lambda: subprocess.run(argv, capture_output=True, check=True, env=env), repeat)
        base = base or wall
        target = f" (limit {limit:g} s)" if limit else ""
        print(f"   {name:<48} {wall:6.3f} s{target}; {wall / base:5.1f}x python -c pass")


def hostile(repeat: int) -> None:
    """Checking large sets, which once took minutes: linear in the files' size."""
    from support.large_sets import many_models, many_states, many_unknown_states, unknown_states_only

    from sensorplan.descriptions.errors import DescriptionError

    def check(paths):
        try:
            load(paths)
        except DescriptionError:  # each unknown state a problem, the first few with a suggestion
            pass

    print("\n5. hostile sizes: check of large description sets (target < 5 s each)")
    for name, make, n in (("10,000 world states", many_states, 10_000), ("3,000 models", many_models, 3_000),
                          ("10,000 unknown states", many_unknown_states, 10_000),
                          ("10,000 unknown only", unknown_states_only, 10_000)):
        with tempfile.TemporaryDirectory() as folder:
            paths = make(Path(folder), n)
            size = sum(p.stat().st_size for p in paths)
            wall = median_time(lambda: check(paths), max(1, repeat // 3))
            print(f"   {name:<22} {size / 2**20:5.1f} MiB: {wall:6.2f} s, {size / wall / 2**20:5.2f} MiB/s")


def general_solver(repeat: int) -> None:
    """Sparse influence diagrams solved by variable elimination, beside pyAgrum's LIMID solver."""
    from support.random_diagrams import sparse_case

    from sensorplan.influence import solve

    try:
        from support.pyagrum_bridge import pyagrum_meu, to_pyagrum
        import pyagrum as gum
    except ImportError:  # pyAgrum comes with the test extra
        gum = None
    print("\n6. general solver: sparse diagrams, 3 decisions (target < 1 s; ratio pyAgrum / ours)")
    print(f"   {'chance':>6} {'ours':>10} {'pyAgrum':>10} {'ratio':>7}")
    for n in (10, 20, 40, 80):
        diagram = sparse_case(0, n_chance=n)
        ours = median_time(lambda: solve(diagram), repeat)
        if gum is None:
            print(f"   {n:>6} {ours * 1e3:8.1f}ms {'-':>10} {'-':>7}")
            continue
        assert abs(solve(diagram).meu - pyagrum_meu(diagram)) < 1e-9
        model = to_pyagrum(diagram)

        def theirs():
            inference = gum.ShaferShenoyLIMIDInference(model)
            inference.addNoForgettingAssumption([d.name for d in diagram.decisions])
            inference.makeInference()

        other = median_time(theirs, repeat)
        print(f"   {n:>6} {ours * 1e3:8.1f}ms {other * 1e3:8.1f}ms {other / ours:6.1f}x")


def _random_problem(rng: np.random.Generator, m: int):
    from sensorplan.influence import ChanceVariable, SensingProblem, SensoryAction

    sizes = [int(rng.integers(2, 4)) for _ in range(int(rng.integers(1, 3)))]
    variables = [ChanceVariable.root(f"v{i}", tuple(f"z{i}{j}" for j in range(q)), rng.dirichlet(np.ones(q)))
                 for i, q in enumerate(sizes)]
    actions = tuple(f"a{k}" for k in range(int(rng.integers(2, 4))))
    utilities = {v.name: rng.normal(0, 10, (len(actions), len(v.states))) for v in variables}
    sensing = []
    for i in range(m):
        v = variables[int(rng.integers(len(variables)))]
        n = int(rng.integers(2, 4))
        sensing.append(SensoryAction(f"m{i}", v.name, tuple(f"x{j}" for j in range(n)),
                                     rng.dirichlet(np.ones(n), size=len(v.states)).T, (float(rng.uniform(0.5, 5)),)))
    return SensingProblem(tuple(variables), actions, utilities, tuple(sensing), delta=float(rng.uniform(0.01, 0.5)))


def lookahead(repeat: int) -> None:
    """The optimal plan by dynamic programming: its time, and its gap to the myopic plan."""
    from sensorplan.influence.lookahead import myopic_plan, optimal_plan
    from sensorplan.sim.door import TABLE_72, UNCERTAINTY, model_world_state, module_requests

    print("\n7. lookahead: exact dynamic programming over beliefs (target: 8 requests to horizon 4 < 1 s)")
    rng = np.random.default_rng(7)
    problem = _random_problem(rng, 8)
    wall = median_time(lambda: optimal_plan(problem, 4), repeat)
    print(f"   8 requests, horizon 4: {wall * 1e3:.1f} ms")
    d = load_library("door")
    print("   door library at Table 7.2's states: optimal and myopic plans (joint semantics)")
    for kind, beta, level, _, _ in TABLE_72[::3]:
        u = UNCERTAINTY[level]
        c = compile_task(d, "door_traverser", State(model_world_state(u)), module_requests(u))
        best, myopic = optimal_plan(c.problem), myopic_plan(c.problem)
        print(f"   {level:<6} (rows {kind}-{kind + 2}): optimal {best.value:8.4f} first {best.first or 'act'}; "
              f"myopic {myopic.value:8.4f} first {myopic.first or 'act'}; gap {best.value - myopic.value:.4g}")
    gaps = []
    for _ in range(500):
        p = _random_problem(rng, int(rng.integers(2, 6)))
        best, myopic = optimal_plan(p), myopic_plan(p)
        gaps.append((best.value - myopic.value) / max(abs(best.value), 1e-12))
    gaps_array = np.array(gaps)
    print(f"   500 random tasks, gap / |optimal|: {np.mean(gaps_array == 0):.0%} zero; median {np.median(gaps_array):.3g}, "
          f"90th percentile {np.quantile(gaps_array, 0.9):.3g}, max {gaps_array.max():.3g}")


def pomdp_peer(repeat: int) -> None:
    """pomdp_py on the same sensing problems: its exact search and POMCP, beside the exact DP."""
    from sensorplan.influence import ChanceVariable, SensingProblem, SensoryAction
    from sensorplan.influence.lookahead import myopic_plan, optimal_plan

    try:
        from pomdp_baseline import exact_value, pomcp_value
    except ImportError:  # pomdp_py comes with the bench extra: pip install -e '.[bench]'
        print("\n8. peer baseline: pomdp_py is not installed (pip install -e '.[bench]')")
        return
    z = ChanceVariable.root("z", ("on", "off"), np.array([0.5, 0.5]))
    weak = np.array([[0.7, 0.3], [0.3, 0.7]])
    two_weak = SensingProblem((z,), ("go", "stay"), {"z": np.array([[1.0, -4.0], [0.0, 0.0]])},
                              tuple(SensoryAction(n, "z", ("yes", "no"), weak, (0.01,)) for n in "ab"), delta=1.0)
    problems = [("two weak sensors", two_weak, 2), ("random, 2 requests", _random_problem(np.random.default_rng(3), 2), 2)]
    print("\n8. peer baseline: pomdp_py on the same problems (exact search and POMCP) beside the exact DP")
    for name, problem, horizon in problems:
        ours = median_time(lambda: optimal_plan(problem, horizon), repeat)
        best, myopic = optimal_plan(problem, horizon).value, myopic_plan(problem, horizon).value
        theirs, seconds = exact_value(problem, horizon)
        assert abs(theirs - best) < 1e-9
        print(f"   {name}: optimal {best:.4g} (myopic {myopic:.4g}); exact DP {ours * 1e3:.2f} ms, pomdp_py value() "
              f"{seconds * 1e3:.0f} ms: {seconds / ours:,.0f}x")
        for sims, episodes in ((1_000, 30), (10_000, 6)):
            reached, per_decision = pomcp_value(problem, horizon, sims, episodes)
            print(f"      POMCP {sims:>6} simulations: value reached {reached:.4g} over {episodes} episodes, "
                  f"{per_decision:.2f} s per decision")


def network_cycle(repeat: int) -> None:
    """The planning cycle on a task whose variables form a network, by each engine, beside the paper's structure."""
    from sensorplan.planner.grants import grant_round

    from sensorplan.influence.engines import choose

    print("\n9. planning cycle on a network (median per cycle, state change to decided grants; ratios to the "
          "paper's structure, whose engine auto picks; target at m = 100: auto on the network within 2x)")
    header = (f"{'m':>5} {'paper, auto':>12} {'network, auto':>14} {'engine':>7} {'ratio':>7} "
              f"{'network, pgmpy':>15} {'ratio':>7}")
    print(header)
    print("-" * len(header))
    for m in (10, 100):
        with tempfile.TemporaryDirectory() as folder:
            paper = load(generate(Path(folder), m, 2, 2))
        with tempfile.TemporaryDirectory() as folder:
            network = load(generate_network(Path(folder), m))
        requests = [Request(f"m{i}", {"s0": 1.0 + i % 5}) for i in range(m)]
        modules = {r.label(): r.model for r in requests}
        level = iter(np.linspace(0.0, 0.9, 10_000_000))

        compilers = {(id(d), e): TaskCompiler(d, "t", e) for d in (paper, network) for e in ("auto", "pgmpy")}

        def cycle(d, engine):
            c = compilers[(id(d), engine)].compile(State({"level": float(next(level))}), requests)
            return grant_round(c, TOKENS, modules, engine=engine)

        a = [e.evsi for e in cycle(network, "auto")]
        b = [e.evsi for e in cycle(network, "pgmpy")]
        assert np.allclose(a, b, atol=1e-9) and len(a) == m
        networked = compile_task(network, "t", State({"level": 0.1}), requests).problem
        assert not networked.independent
        used = choose("auto", networked).name
        inner = max(1, 200 // m)
        t_paper = median_time(lambda: cycle(paper, "auto"), repeat, inner)
        t_auto = median_time(lambda: cycle(network, "auto"), repeat, inner)
        t_pgmpy = median_time(lambda: cycle(network, "pgmpy"), max(1, repeat // 3), 1)
        print(f"{m:>5} {t_paper * 1e3:>10.2f}ms {t_auto * 1e3:>12.2f}ms {used:>7} {t_auto / t_paper:>6.1f}x "
              f"{t_pgmpy * 1e3:>13.1f}ms {t_pgmpy / t_paper:>6.0f}x", flush=True)


def kilo_cycle(repeat: int) -> None:
    """The planning cycle at m = 1000 requests, against the aim of 1000 modules at a 1 kHz cycle."""
    print("\n11. planning cycle at m = 1000 (aim: 1000 modules at a 1 kHz cycle, 1 ms per cycle)")
    print(f"{'n':>3} {'q':>3} {'cycle':>10} {'EVSI+rank':>10} {'cycle rate':>11} {'from 1 kHz':>11}")
    for n, q in ((2, 2), (4, 8)):
        with tempfile.TemporaryDirectory() as folder:
            d = load(generate(Path(folder), 1000, n, q))
        requests = [Request(f"m{i}", {"s0": 1.0 + i % 5}) for i in range(1000)]
        sensors = [r.sensors for r in requests]
        level = iter(np.linspace(0.0, 0.9, 10_000_000))
        compiler = TaskCompiler(d, "t")
        compiled = compiler.compile(State({"level": 0.3}), requests)
        t_cycle = median_time(lambda: _grant(compiler.compile(State({"level": float(next(level))}), requests),
                                             sensors), repeat, 2)
        t_rank = median_time(lambda: _grant(compiled, sensors), repeat, 2)
        print(f"{n:>3} {q:>3} {t_cycle * 1e3:>8.2f}ms {t_rank * 1e3:>8.2f}ms {1 / t_cycle:>8.0f} Hz "
              f"{t_cycle / 1e-3:>9.1f}x", flush=True)


def _chain(k: int, m: int):
    """k binary variables in a chain, m requests each about two neighbours: a network of 2**k dense entries."""
    from sensorplan.influence import ChanceVariable, SensingProblem, SensoryAction

    rng = np.random.default_rng(k)
    variables = [ChanceVariable.root("v0", ("a", "b"), np.array([0.4, 0.6]))]
    for i in range(1, k):
        p = rng.uniform(0.1, 0.9, 2)
        variables.append(ChanceVariable(f"v{i}", ("a", "b"), (f"v{i - 1}",), np.array([p, 1 - p])))
    sensing = []
    for j in range(m):
        i = int(rng.integers(0, k - 1))
        table = rng.dirichlet(np.ones(2), size=(2, 2)).transpose(2, 0, 1)
        sensing.append(SensoryAction(f"r{j}", (f"v{i}", f"v{i + 1}"), ("x", "y"), table, (1.0,)))
    utilities = {"v0": rng.normal(0, 10, (2, 2)), f"v{k - 1}": rng.normal(0, 10, (2, 2))}
    return SensingProblem(tuple(variables), ("go", "stay"), utilities, tuple(sensing))


def engine_crossover(repeat: int) -> None:
    """Where the dense belief of the fast engine stops beating pgmpy's variable elimination: auto's bound."""
    from sensorplan.influence import engines

    print(f"\n12. engines on a network of k binary variables, 10 requests (auto: fast up to "
          f"{engines.AUTO_DENSE_LIMIT} dense entries)")
    print(f"{'k':>3} {'entries':>9} {'fast':>10} {'pgmpy':>10} {'pgmpy/fast':>11} {'auto':>6}")
    for k in (8, 12, 14, 16, 18, 20):
        problem = _chain(k, 10)
        fast = engines.valuation(problem, "joint", "fast").evsi
        slow = engines.valuation(problem, "joint", "pgmpy").evsi
        assert np.allclose(fast, slow, atol=1e-9)
        t_fast = median_time(lambda: engines.valuation(problem, "joint", "fast"), max(1, repeat // 2))
        t_pgmpy = median_time(lambda: engines.valuation(problem, "joint", "pgmpy"), max(1, repeat // 2))
        print(f"{k:>3} {2 ** k:>9} {t_fast * 1e3:>8.2f}ms {t_pgmpy * 1e3:>8.2f}ms {t_pgmpy / t_fast:>10.1f}x "
              f"{engines.choose('auto', problem).name:>6}", flush=True)


def study_scaling(repeat: int) -> None:
    """A sim-world study of 200 episodes: a plain serial loop, then Dask with 1 and 2 workers."""
    from sensorplan.sim.study.cluster import dask_client, run_pending
    from sensorplan.sim.study.design import StudyDesign
    from sensorplan.sim.study.episodes import Files, run_batch
    from sensorplan.sim.study.store import ResultStore

    print("\n10. study: 200 episodes in the pybullet world (targets: 2 workers >= 1.7x 1 worker on 2 cores; "
          "1 worker within 10 % of the serial loop)")
    design = StudyDesign("sim", (5.0, 45.0, 90.0, 135.0), (0.05, 0.18, 0.3, 0.4, 0.45), runs=10, seed=0)
    specs = list(design.episodes())
    files = Files.of([], False)
    run_batch(specs[:2], design, files)  # pybullet imported and connected, as a worker is after its first task
    times = {}
    start = time.perf_counter()
    serial = run_batch(specs, design, files)
    times["serial loop"] = time.perf_counter() - start
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as folder, dask_client(workers, None) as client:
            client.gather([client.submit(run_batch, specs[:2], design, files, workers=[w], pure=False)
                           for w in client.scheduler_info()["workers"]])  # each worker warmed as above
            store = ResultStore(folder, design, files.digest)
            store.open()
            start = time.perf_counter()
            run_pending(specs, design, files, store, client)
            times[f"Dask, {workers} worker{'s' if workers > 1 else ''}"] = time.perf_counter() - start
            kept = sorted((r["beta"], r["uncertainty"], r["seed"], r["actions"]) for r in store.table().to_pylist())
        assert kept == sorted((r["beta"], r["uncertainty"], r["seed"], r["actions"]) for r in serial)
    print(f"{'':>16} {'seconds':>8} {'episodes/s':>11}")
    for name, t in times.items():
        print(f"{name:>16} {t:>8.2f} {len(specs) / t:>11.1f}")
    one, two = times["Dask, 1 worker"], times["Dask, 2 workers"]
    print(f"2 workers / 1 worker: {one / two:.2f}x faster; 1 worker / serial loop: "
          f"{(one / times['serial loop'] - 1) * 100:+.1f} % (cluster start not counted; {os.cpu_count()} cpus)")


def task_study(repeat: int) -> None:
    """A model-world study of the factory task (three modules): episodes per second per worker."""
    from sensorplan.descriptions.loader import library_files, load_library
    from sensorplan.sim.study.cluster import dask_client, run_pending
    from sensorplan.sim.study.episodes import Files, run_batch
    from sensorplan.sim.study.store import ResultStore
    from sensorplan.sim.study.task_study import TaskStudy
    from sensorplan.sim.task_episode import run_task

    print("\n11. task study: the factory task's model world, 3 modules (target: >= 2000 episodes/s per worker)")
    d = load_library("factory")
    requests = tuple(m.default_request() for m in d.models.values())
    design = TaskStudy("inspect_machine", requests, runs=max(2000, 1000 * repeat), seed=0)
    specs = list(design.episodes())
    files = Files.of([str(p) for p in library_files("factory")], False)
    rates = {}
    start = time.perf_counter()
    for spec in specs[:300]:
        run_task(d, "inspect_machine", requests, seed=spec.seed)
    rates["run_task, one by one"] = 300 / (time.perf_counter() - start)
    run_batch(specs[:50], design, files)  # the worker's compiler and memo made, as after its first batch
    start = time.perf_counter()
    run_batch(specs, design, files)
    rates["a worker's batch"] = len(specs) / (time.perf_counter() - start)
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as folder, dask_client(workers, None) as client:
            client.gather([client.submit(run_batch, specs[:50], design, files, workers=[w], pure=False)
                           for w in client.scheduler_info()["workers"]])
            store = ResultStore(folder, design, files.digest)
            store.open()
            start = time.perf_counter()
            run_pending(specs, design, files, store, client)
            rate = len(specs) / (time.perf_counter() - start)
            rates[f"Dask, {workers} worker{'s' if workers > 1 else ''}"] = rate
            assert store.table().num_rows == len(specs)
    base = rates["run_task, one by one"]
    print(f"{'':>22} {'episodes/s':>11} {'per worker':>11} {'vs one by one':>14}")
    for name, rate in rates.items():
        workers = 2 if name.endswith("2 workers") else 1
        print(f"{name:>22} {rate:>11.0f} {rate / workers:>11.0f} {rate / base:>13.1f}x")
    print(f"({len(specs)} episodes; one by one: a compiler, a memo and an event loop per episode; "
          f"{os.cpu_count()} cpus)")


def _million_row_study(folder: Path, runs: int, seed: int = 0) -> dict[str, np.ndarray]:
    """A factory study folder of ``runs`` rows whose reports are drawn, in columns, from known tables (each run
    one report of each probe under a drawn truth); the true tables, by model.  Written as the study writes
    (its ``_study.json`` and Parquet chunks of its schema), without running the episodes."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from sensorplan.descriptions.loader import library_files
    from sensorplan.learning.samples import reports_type
    from sensorplan.sim.study.episodes import Files
    from sensorplan.sim.study.store import ResultStore
    from sensorplan.sim.study.task_study import TaskStudy

    d = load_library("factory")
    files = Files.of([str(p) for p in library_files("factory")], False)
    design = TaskStudy("inspect_machine", tuple(m.default_request() for m in d.models.values()), runs=runs, seed=seed)
    store = ResultStore(folder, design, files.digest)
    store.open()
    schema = store.schema()
    rng = np.random.default_rng(seed)
    states = ("machine_ok", "machine_worn", "machine_broken")
    truths = {"thermo": np.array([[0.2, 0.6, 0.85], [0.8, 0.4, 0.15]]),
              "vibration": np.array([[0.7, 0.25, 0.1], [0.2, 0.5, 0.3], [0.1, 0.25, 0.6]]),
              "inspector": np.array([[0.9, 0.8, 0.35], [0.1, 0.2, 0.65]])}
    names = {m: np.array(d.models[m].report_names(), dtype=object) for m in truths}
    chunk = 100_000
    for start in range(0, runs, chunk):
        n = min(chunk, runs - start)
        z = rng.choice(3, size=n, p=[0.6, 0.3, 0.1])
        models, reports = [], []
        for m, table in truths.items():
            cumulative = np.cumsum(table[:, z], axis=0)
            x = (rng.random(n)[None, :] > cumulative).sum(axis=0)
            models.append(np.full(n, m, dtype=object))
            reports.append(names[m][x])
        flat_model = np.stack(models, axis=1).reshape(-1)
        flat_report = np.stack(reports, axis=1).reshape(-1)
        empty_state = pa.array([[]] * (3 * n), pa.map_(pa.string(), pa.float64()))
        structs = pa.StructArray.from_arrays([pa.array(flat_model, pa.string()), pa.array(flat_report, pa.string()),
                                              empty_state], fields=list(reports_type().value_type))
        listed = pa.ListArray.from_arrays(pa.array(np.arange(0, 3 * n + 1, 3), pa.int32()), structs)
        utility = np.choose(z, [100.0, 40.0, -200.0])
        columns = {"seed": pa.array(np.arange(start, start + n) + seed, pa.int64()),
                   "truth": pa.array(np.array([f"machine={s}" for s in states], dtype=object)[z], pa.string()),
                   "actions": pa.array(np.full(n, "thermo,vibration,inspector", dtype=object), pa.string()),
                   "actuator_action": pa.array(np.full(n, "run", dtype=object), pa.string()),
                   "utility": pa.array(utility), "sensing_cost": pa.array(np.full(n, 6.5)),
                   "delta": pa.array(np.ones(n)), "clairvoyant_utility": pa.array(np.choose(z, [100.0, 80.0, 50.0])),
                   "right": pa.array(z == 0), "sensing_time": pa.array(np.full(n, 7.0)),
                   "wall_time": pa.array(np.zeros(n)), "reports": listed}
        pq.write_table(pa.table(columns, schema=schema), folder / f"part-{start:09d}.parquet")
    return truths


def _measured(argv: list[str]) -> tuple[float, float, str]:
    """A command's wall seconds, its peak resident memory in GB, and its output (one process of its own)."""
    import subprocess

    # VmHWM, the peak of this process's own memory map: ru_maxrss would count the parent's, copied at fork.
    code = ("import re, sys, time; from sensorplan.cli.main import main; t = time.perf_counter(); "
            "c = main(sys.argv[1:]); hwm = re.search(r'VmHWM:\\s+(\\d+)', open('/proc/self/status').read()); "
            "print('__TIME__', time.perf_counter() - t, hwm.group(1), file=sys.stderr); sys.exit(c)")
    done = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, check=True)
    _, seconds, kilobytes = done.stderr.strip().splitlines()[-1].split()
    return float(seconds), float(kilobytes) / 2**20, done.stdout


def learning(repeat: int) -> None:
    """Learning from a million study rows, read with pyarrow: each method's time and peak memory, beside
    pyarrow reading the rows and Python holding them as dicts; the study summary grouped in columns, beside
    the same summary from the rows as dicts."""
    import json

    import pyarrow.dataset as ds

    from sensorplan.descriptions.loader import library_files
    from sensorplan.sim.study.task_study import net_value, summarise

    runs = 1_000_000
    print(f"\n14. learning from {runs:,} study rows (target: < 30 s and < 2 GB each)")
    with tempfile.TemporaryDirectory() as folder:
        truths = _million_row_study(Path(folder), runs)
        files = [str(p) for p in library_files("factory")]
        start = time.perf_counter()
        table = ds.dataset(folder, format="parquet").to_table()
        read = time.perf_counter() - start
        start = time.perf_counter()
        as_dicts = table.to_pylist()
        dicts = time.perf_counter() - start
        print(f"{'':>24} {'seconds':>8} {'peak GB':>8} {'vs reading':>11} {'max error':>10}")
        print(f"{'pyarrow reads the rows':>24} {read:>8.2f} {'':>8} {1.0:>10.1f}x")
        print(f"{'the rows as Python dicts':>24} {dicts:>8.2f} {'':>8} {dicts / read:>10.1f}x")
        for method in ("mle", "bayes", "em"):
            seconds, gigabytes, out = _measured(["learn", *files, "--task", "inspect_machine", "--from", folder,
                                                 "--method", method, "--json"])
            doc = json.loads(out)
            error = max(abs(e["p"] - truths[m["model"]][m["reports"].index(e["report"]),
                                                        ("machine_ok", "machine_worn",
                                                         "machine_broken").index(e["states"]["machine"])])
                        for m in doc["models"] for e in m["entries"])
            print(f"{'learn --method ' + method:>24} {seconds:>8.2f} {gigabytes:>8.2f} {seconds / read:>10.1f}x "
                  f"{error:>10.4f}")
        start = time.perf_counter()
        summary = summarise(table)
        grouped = time.perf_counter() - start
        start = time.perf_counter()
        by_rows = float(np.mean([net_value(r) for r in as_dicts]))
        by_rows_time = time.perf_counter() - start + dicts
        assert abs(by_rows - summary.mean) < 1e-9
        print(f"{'summary, in columns':>24} {grouped:>8.2f} {'':>8} {grouped / read:>10.1f}x")
        print(f"{'summary, from dicts':>24} {by_rows_time:>8.2f} {'':>8} {by_rows_time / read:>10.1f}x  "
              f"(columns {by_rows_time / grouped:.0f}x faster)")
    print("(max error: the largest |learned - true| over every entry; em learns without the truth, from the "
          "reports and the outcomes)")


#: The bnlearn networks of the ``bnlearn`` section, smallest first.
BNLEARN = ("asia", "child", "insurance", "alarm", "hailfinder", "hepar2", "win95pts", "andes", "pathfinder")
#: Networks whose junction tree, calibrated for every state of H at once, would pass the size limit: valued
#: for some of H's states at a time.
SLICED = ("water", "mildew", "munin")


def _bnlearn_problem(name: str, rng: np.random.Generator):
    """The network as a sensing problem: a decision of |H| actions with random utilities on one hypothesis node
    H (the middle one in the network's order), and a perfect observation of every other node."""
    from sensorplan.descriptions.networks import read_network
    from sensorplan.influence.sensing import SensingProblem, SensoryAction

    net = read_network(f"bnlearn:{name}", ".", True)
    variables = tuple(ChanceVariable(v.name, v.states, v.parents, v.cpt) for v in net.variables)
    hypothesis = variables[len(variables) // 2]
    utility = rng.normal(0.0, 10.0, size=(hypothesis.card, hypothesis.card))
    sensing = tuple(SensoryAction(f"see_{v.name}", v.name, v.states, np.eye(v.card)) for v in variables
                    if v.name != hypothesis.name)
    actions = tuple(f"a{k}" for k in range(hypothesis.card))
    return SensingProblem(variables, actions, {hypothesis.name: utility}, sensing), hypothesis


def _pyagrum_limid(bn, problem, hypothesis, nodes) -> list[float]:
    """The EVSI of observing each of ``nodes``, by building the influence diagram and re-solving it with each
    observation arc: what pyAgrum's LIMID solver offers."""
    import pyagrum as gum

    def solved(observed: str | None) -> float:
        diagram = gum.InfluenceDiagram()
        for name in bn.names():
            diagram.addChanceNode(bn.variable(name))
        for a, b in bn.arcs():
            diagram.addArc(bn.variable(a).name(), bn.variable(b).name())
        for name in bn.names():
            diagram.cpt(name).fillWith(bn.cpt(name))
        decide = diagram.addDecisionNode(gum.LabelizedVariable("decide", "", list(problem.actions)))
        gain = diagram.addUtilityNode(gum.LabelizedVariable("gain", "", 1))
        diagram.addArc(decide, gain)
        diagram.addArc(hypothesis.name, "gain")
        if observed is not None:
            diagram.addArc(observed, "decide")
        table = problem.utilities[hypothesis.name]
        for a in range(len(problem.actions)):
            for h in range(hypothesis.card):
                diagram.utility(gain)[{"decide": a, hypothesis.name: h}] = float(table[a, h])
        inference = gum.ShaferShenoyLIMIDInference(diagram)
        inference.makeInference()
        return float(inference.MEU()["mean"])

    base = solved(None)
    return [solved(n) - base for n in nodes]


#: Rounds of the bnlearn section: each times ours, the hand-written pyAgrum and the LIMID re-solve in turn.
ROUNDS = 3

#: Seconds beyond which one LIMID re-solve of every node is timed once rather than once a round.
LIMID_ONCE = 2.0


def bnlearn_voi(repeat: int) -> None:
    """Every node of a bnlearn network valued as an observation, for one decision on one hypothesis node."""
    from support.pyagrum_bridge import pyagrum_bn, pyagrum_pair_evsi

    from sensorplan.influence.engines import valuation as value

    rng = np.random.default_rng(0)
    try:
        import pyagrum  # noqa: F401
    except ImportError:
        pyagrum = None
    print("\nbnlearn: the EVSI of observing every node, a decision of |H| actions with random utilities on H")
    print(f"{'network':>11} {'nodes':>5} {'H':>14} {'|H|':>3} {'ours':>9} {'pyAgrum LP':>11} {'ratio':>6} "
          f"{'LIMID re-solve':>15} {'x ours':>7} {'max |diff|':>10}")
    with tempfile.TemporaryDirectory() as folder:
        for name in BNLEARN:
            problem, hypothesis = _bnlearn_problem(name, rng)
            ours_fn = lambda: value(problem, engine="fast")  # noqa: E731
            evsi = ours_fn().evsi
            row = f"{name:>11} {len(problem.variables):>5} {hypothesis.name[:14]:>14} {hypothesis.card:>3} "
            if pyagrum is None:
                print(row + f"{steady_time(ours_fn, repeat) * 1e3:>7.2f}ms  (pyAgrum not installed)")
                continue
            bn = pyagrum_bn(problem.variables, folder)
            hand_fn = lambda: pyagrum_pair_evsi(bn, problem, hypothesis)  # noqa: E731
            theirs = np.array(hand_fn())
            nodes = [s.variables[0] for s in problem.sensing]
            # Rounds of the three, one after another, so that a spell of a busy machine slows all three alike.
            ours_times, hand_times, limid_times = [], [], []
            for _ in range(ROUNDS):
                ours_times.append(steady_time(ours_fn, repeat))
                hand_times.append(steady_time(hand_fn, repeat))
                if not limid_times or limid_times[0] < LIMID_ONCE:
                    started = time.perf_counter()
                    limid = _pyagrum_limid(bn, problem, hypothesis, nodes)
                    limid_times.append(time.perf_counter() - started)
            ours, hand = statistics.median(ours_times), statistics.median(hand_times)
            limid_time = statistics.median(limid_times)
            diff = max(float(np.max(np.abs(evsi - theirs))), float(np.max(np.abs(evsi - np.array(limid)))))
            print(row + f"{ours * 1e3:>7.2f}ms {hand * 1e3:>9.2f}ms {ours / hand:>5.2f}x {limid_time * 1e3:>13.0f}ms "
                        f"{limid_time / ours:>6.0f}x {diff:>10.1e}")
    print("ours: the fast engine's valuation (the dense joint up to 2**16 entries, else the junction tree built "
          "and calibrated for the |H| cases at once); pyAgrum LP: LazyPropagation with |H| + 1 evidence runs "
          f"(both: medians of timings of at least 20 ms, in each of {ROUNDS} rounds);\nLIMID re-solve: the influence "
          "diagram solved once and again with each observation arc (once a round, or once where that takes over "
          f"{LIMID_ONCE:.0f} s); each column the median of its rounds; ratio = ours / pyAgrum LP")
    if pyagrum is not None:
        _bnlearn_sliced(repeat)


def _bnlearn_sliced(repeat: int) -> None:
    """The networks of :data:`SLICED`, ours against the hand-written pyAgrum (a LIMID re-solve of every node
    would take hours)."""
    from sensorplan.influence import junction
    from sensorplan.influence.engines import valuation as value
    from sensorplan.influence.limits import MAX_TABLE_ENTRIES
    from support.pyagrum_bridge import pyagrum_bn, pyagrum_pair_evsi

    rng = np.random.default_rng(0)
    print("\nbnlearn, beyond the limit for every state of H at once: the junction tree calibrated for some of "
          "H's states at a time")
    print(f"{'network':>11} {'nodes':>5} {'H':>14} {'|H|':>3} {'slices':>6} {'ours':>9} {'pyAgrum LP':>11} "
          f"{'ratio':>6} {'max |diff|':>10}")
    with tempfile.TemporaryDirectory() as folder:
        for name in SLICED:
            problem, hypothesis = _bnlearn_problem(name, rng)
            one, _ = junction.per_state_entries(junction.build(problem.variables), hypothesis.name)
            slices = -(-hypothesis.card // max(1, MAX_TABLE_ENTRIES // one))
            ours_fn = lambda: value(problem, engine="fast")  # noqa: E731
            evsi = ours_fn().evsi
            bn = pyagrum_bn(problem.variables, folder)
            hand_fn = lambda: pyagrum_pair_evsi(bn, problem, hypothesis)  # noqa: E731
            diff = float(np.max(np.abs(evsi - np.array(hand_fn()))))
            ours_times, hand_times = [], []
            for _ in range(ROUNDS):  # a call takes seconds: 3 timings a round
                ours_times.append(steady_time(ours_fn, min(repeat, 3)))
                hand_times.append(steady_time(hand_fn, min(repeat, 3)))
            ours, hand = statistics.median(ours_times), statistics.median(hand_times)
            print(f"{name:>11} {len(problem.variables):>5} {hypothesis.name[:14]:>14} {hypothesis.card:>3} "
                  f"{slices:>6} {ours * 1e3:>7.0f}ms {hand * 1e3:>9.0f}ms {ours / hand:>5.2f}x {diff:>10.1e}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="timings per median")
    parser.add_argument("--quick", action="store_true", help="m up to 100 only")
    sections = {"cycle": lambda r: planning_cycle(r, args.quick), "network": network_cycle,
                "descriptions": descriptions,
                "door": door_episode, "start-up": start_up, "hostile": hostile, "solver": general_solver,
                "lookahead": lookahead, "pomdp": pomdp_peer, "study": study_scaling, "task-study": task_study,
                "kilo": kilo_cycle,
                "engines": engine_crossover, "bnlearn": bnlearn_voi, "learn": learning}
    parser.add_argument("--section", action="append", choices=sections, help="run only these sections")
    args = parser.parse_args()
    print(f"machine: {machine()}")
    for name in args.section or sections:
        sections[name](args.repeat)


if __name__ == "__main__":
    main()
