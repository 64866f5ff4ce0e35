"""Generated description sets for the benchmarks: one task, m module models.

The task has q world states in one variable, two actuator actions and utilities
that depend on a state variable ``level``; every model has n reports whose
probabilities depend on ``level`` too, so that every planning cycle must
re-evaluate every table.  Numbers come from a seeded generator.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def generate(folder: Path, m: int, n: int = 2, q: int = 2, seed: int = 0) -> list[Path]:
    """Write sensors.desc, task.desc and models.desc into ``folder``; return their paths."""
    rng = np.random.default_rng(seed)
    states = [f"z{i}" for i in range(q)]
    reports = [f"x{j}" for j in range(n)]
    (folder / "sensors.desc").write_text('%%\nsensor "s0" { 3 "stime" }\nsensor "s1" { 2 "1.5 * stime" }\n')
    u = "\n".join(f'        U( {a} , {z} ) = "{rng.uniform(-50, 50):.3f} + {rng.uniform(-5,5):.3f} * level"'
                  for a in ("go", "abort") for z in states)
    pri = "\n".join(f'        P( {z} ) = "{1/q}"' for z in states)
    (folder / "task.desc").write_text(f'''%aa go abort
%ws {" ".join(states)}
%%
task "t" {{
    modules {{ {" ".join(f"m{i}" for i in range(m))} }}
    actuator_actions {{ go abort }}
    world_states {{ {" ".join(states)} }}
    delta = "0.01"
    utilities {{
{u}
    }}
    priors {{
{pri}
    }}
}}
''')
    blocks = []
    for i in range(m):
        probs = []
        for z in states:
            w = rng.dirichlet(np.ones(n))
            for j, x in enumerate(reports[:-1]):
                probs.append(f'        P( {x} | {z} ) = "{w[j]:.4f} * (1 - level) + {1/n:.4f} * level"')
            rest = " - ".join(f"({w[j]:.4f} * (1 - level) + {1/n:.4f} * level)" for j in range(n - 1))
            probs.append(f'        P( {reports[-1]} | {z} ) = "1 - {rest}"')
        blocks.append(f'mmodel "m{i}" {{\n    reports {{ {" ".join(reports)} }}\n    world_states {{ {" ".join(states)} }}\n    probs {{\n' + "\n".join(probs) + "\n    }\n}\n")
    (folder / "models.desc").write_text(f"%r {' '.join(reports)}\n%%\n" + "\n".join(blocks))
    return [folder / "sensors.desc", folder / "task.desc", folder / "models.desc"]


def generate_network(folder: Path, m: int, seed: int = 0) -> list[Path]:
    """A task whose variables form a network (door depends on time) and m models, some about two variables.

    Utilities and tables depend on ``level``, as in :func:`generate`, so every cycle
    re-evaluates them.  Written into ``folder``; returns the paths.
    """
    rng = np.random.default_rng(seed)
    variables = {"time": ["night", "day"], "door": ["open", "closed"], "pos": ["cor", "wrong"]}
    states = [z for zs in variables.values() for z in zs]
    (folder / "sensors.desc").write_text('%%\nsensor "s0" { 3 "stime" }\nsensor "s1" { 2 "1.5 * stime" }\n')
    u = "\n".join(f'        U( {a} , {z} ) = "{rng.uniform(-50, 50):.3f} + {rng.uniform(-5, 5):.3f} * level"'
                  for a in ("go", "abort") for v in ("door", "pos") for z in variables[v])
    (folder / "task.desc").write_text(f'''%aa go abort
%ws {" ".join(states)}
%%
task "t" {{
    modules {{ {" ".join(f"m{i}" for i in range(m))} }}
    actuator_actions {{ go abort }}
    world_states {{ {" ".join(states)} }}
    variables {{ {" ".join(f"{v} {{ {' '.join(zs)} }}" for v, zs in variables.items())} }}
    delta = "0.01"
    utilities {{
{u}
    }}
    priors {{
        P( night ) = "0.35"
        P( day ) = "0.65"
        P( open | night ) = "0.2"
        P( closed | night ) = "0.8"
        P( open | day ) = "0.75"
        P( closed | day ) = "0.25"
        P( cor ) = "0.8"
        P( wrong ) = "0.2"
    }}
}}
''')
    blocks = []
    names = list(variables)
    for i in range(m):
        spoken = [names[i % 3]] + ([names[(i + 1) % 3]] if i % 2 else [])
        combos = [[]]
        for v in spoken:
            combos = [c + [z] for c in combos for z in variables[v]]
        probs = []
        for c in combos:
            w = float(rng.uniform(0.05, 0.95))
            given = " , ".join(c)
            probs.append(f'        P( x0 | {given} ) = "{w:.4f} * (1 - level) + 0.5 * level"')
            probs.append(f'        P( x1 | {given} ) = "1 - ({w:.4f} * (1 - level) + 0.5 * level)"')
        listed = " ".join(z for v in spoken for z in variables[v])
        blocks.append(f'mmodel "m{i}" {{\n    reports {{ x0 x1 }}\n    world_states {{ {listed} }}\n    probs {{\n'
                      + "\n".join(probs) + "\n    }\n}\n")
    (folder / "models.desc").write_text("%r x0 x1\n%%\n" + "\n".join(blocks))
    return [folder / "sensors.desc", folder / "task.desc", folder / "models.desc"]
