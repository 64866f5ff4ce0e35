"""Large description sets, written to a folder: the shapes that once made checking quadratic."""

from __future__ import annotations

from pathlib import Path


def many_states(folder: Path, q: int) -> list[Path]:
    """One task with ``q`` world states in one variable, and two models over all of them."""
    states = [f"z{i}" for i in range(q)]
    return _write(folder, [tuple(states)], "0.5")


def many_unknown_states(folder: Path, q: int) -> list[Path]:
    """:func:`many_states`, with a variables block that misspells every one of its ``q`` states."""
    paths = many_states(folder, q)
    task = paths[1]
    listed = " ".join(f"z{i}x" for i in range(q))
    task.write_text(task.read_text().replace("  delta = ", f"  variables {{ v {{ {listed} }} }}\n  delta = ", 1))
    return paths


def unknown_states_only(folder: Path, q: int) -> list[Path]:
    """A task of ``q`` world states whose variables block lists ``q`` states it does not have, and nothing
    else to check: the cost of naming ``q`` unknown names among ``q`` known ones, each a problem."""
    states = " ".join(f"z{i}" for i in range(q))
    listed = " ".join(f"z{i}x" for i in range(q))
    (folder / "task.desc").write_text(
        f"%aa go abort\n%ws {states}\n%%\ntask \"t\" {{\n  modules {{ m0 }}\n  actuator_actions {{ go abort }}\n"
        f"  world_states {{ {states} }}\n  variables {{ v {{ {listed} }} }}\n  delta = \"0.01\"\n"
        f"  utilities {{ U( go , z0 ) = \"1\" }}\n}}\n")
    (folder / "models.desc").write_text('%r x0 x1\n%%\nmmodel "m0" { reports { x0 x1 } world_states { z0 z1 } '
                                        'probs { P( x0 | z0 ) = "1" P( x1 | z0 ) = "0" P( x0 | z1 ) = "0" '
                                        'P( x1 | z1 ) = "1" } }\n')
    return [folder / "task.desc", folder / "models.desc"]


def many_models(folder: Path, m: int) -> list[Path]:
    """One task with ``m`` modules, each with its own model over its own two-state variable."""
    return _write(folder, [(f"v{i}_a", f"v{i}_b") for i in range(m)], "0.5")


def _write(folder: Path, variables: list[tuple[str, ...]], prior: str) -> list[Path]:
    states = [z for v in variables for z in v]
    models = len(variables) if len(variables) > 1 else 2
    (folder / "sensors.desc").write_text('%%\nsensor "s0" { 3 "stime" }\n')
    utilities = "\n".join(f'    U( {a} , {z} ) = "{k % 7} + 0.5 * level"'
                          for a in ("go", "abort") for k, z in enumerate(states))
    priors = "\n".join(f'    P( {z} ) = "{1 / len(v)!r}"' for v in variables for z in v)
    (folder / "task.desc").write_text(
        f"%aa go abort\n%ws {' '.join(states)}\n%%\ntask \"t\" {{\n"
        f"  modules {{ {' '.join(f'm{i}' for i in range(models))} }}\n"
        f"  actuator_actions {{ go abort }}\n  world_states {{ {' '.join(states)} }}\n  delta = \"0.01\"\n"
        f"  utilities {{\n{utilities}\n  }}\n  priors {{\n{priors}\n  }}\n}}\n")
    blocks = []
    for i in range(models):
        v = variables[i % len(variables)]
        probs = " ".join(f'P( x0 | {z} ) = "0.8" P( x1 | {z} ) = "0.2"' for z in v)
        blocks.append(f'mmodel "m{i}" {{ reports {{ x0 x1 }} world_states {{ {" ".join(v)} }} probs {{ {probs} }} }}')
    (folder / "models.desc").write_text("%r x0 x1\n%%\n" + "\n".join(blocks) + "\n")
    return [folder / "sensors.desc", folder / "task.desc", folder / "models.desc"]
