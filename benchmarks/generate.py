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
