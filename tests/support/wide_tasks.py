"""Description text of a task with many world variables around one variable x, for the size limits' tests."""

from __future__ import annotations


def wide_task(variables: dict[str, list[str]], roots: dict[str, str], given: list[str],
              with_model: bool = False) -> str:
    """A task ``t``: the ``variables``, each with the prior ``roots[state]``, and x whose priors are given the
    states ``given`` (its parents, one state each; the other combinations left out), with utilities on x.
    ``with_model`` adds a module ``m`` that reports x exactly."""
    states = " ".join(z for zs in variables.values() for z in zs)
    block = "\n".join(f"        {v} {{ {' '.join(zs)} }}" for v, zs in variables.items())
    priors = "\n".join(f'        P( {z} ) = "{p}"' for z, p in roots.items())
    condition = " , ".join(given)
    model = """
mmodel "m" {
    reports { seen unseen }
    world_states { x_yes x_no }
    probs {
        P( seen | x_yes ) = "1"
        P( unseen | x_yes ) = "0"
        P( seen | x_no ) = "0"
        P( unseen | x_no ) = "1"
    }
}
""" if with_model else ""
    return f"""%aa go stay
%ws {states} x_yes x_no
{"%r seen unseen" if with_model else ""}
%%
task "t" {{
    modules {{ {"m" if with_model else ""} }}
    actuator_actions {{ go stay }}
    world_states {{ {states} x_yes x_no }}
    variables {{
{block}
        x {{ x_yes x_no }}
    }}
    delta = "1"
    utilities {{
        U( go , x_yes ) = "1"
        U( go , x_no ) = "0"
        U( stay , x_yes ) = "0"
        U( stay , x_no ) = "0"
    }}
    priors {{
{priors}
        P( x_yes | {condition} ) = "0.5"
        P( x_no | {condition} ) = "0.5"
    }}
}}
{model}"""
