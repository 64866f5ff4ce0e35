"""Writing influence diagrams for other tools.

The chance part goes out through pgmpy's own writers (XMLBIF, BIF, XDSL, Hugin
NET).  Those writers know nothing of decisions and utilities, so the whole
diagram is written here in the two formats that carry them: BIFXML as pyAgrum
reads it (``pyagrum.loadID``), and the Hugin NET language (``decision`` and
``utility`` nodes; a decision's potential lists its information parents and has
no data).  The no-forgetting arcs are written out: each decision's information
parents are everything it and every earlier decision observes, and every earlier
decision, so that a reader that assumes no such thing (pyAgrum's LIMID reading by
default) solves the diagram as sensorplan does.

Which tool reads which format, and the file name it wants (:data:`SUFFIXES`):
``xmlbif`` pgmpy, pyAgrum and Weka; ``bif`` pgmpy, pyAgrum and the bnlearn
repository; ``xdsl`` GeNIe and SMILE; ``net`` (the chance part) and ``id-net`` (the
whole diagram) Hugin; ``id-bifxml`` pyAgrum's ``loadID``.
"""

from __future__ import annotations

import os
import tempfile
import warnings
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # numpy and pgmpy are imported only when a diagram is written
    import numpy as np

    from .diagram import InfluenceDiagram
    from .network import ChanceNetwork

BN_FORMATS = ("xmlbif", "bif", "xdsl", "net")
ID_FORMATS = ("id-bifxml", "id-net")
FORMATS = BN_FORMATS + ID_FORMATS
#: The file-name endings each format's readers accept, the first the one to use.
SUFFIXES = {"xmlbif": (".xmlbif", ".bifxml", ".xml"), "bif": (".bif",), "xdsl": (".xdsl",), "net": (".net",),
            "id-bifxml": (".bifxml", ".xml", ".xmlbif"), "id-net": (".net",)}


def escape(text: str) -> str:
    """XML character data: ``&``, ``<`` and ``>`` escaped (as ``xml.sax.saxutils.escape``, whose import
    pulls in ``urllib`` and ``http``)."""
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def _number(x: float) -> str:
    return repr(float(x))


def bn_text(network: ChanceNetwork, fmt: str) -> str:
    """The chance part in one of pgmpy's formats (:data:`BN_FORMATS`)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        from pgmpy.readwrite import BIFWriter, XDSLWriter, XMLBIFWriter
    if fmt == "net":
        return bn_net(network)
    writers = {"xmlbif": XMLBIFWriter, "bif": BIFWriter, "xdsl": XDSLWriter}
    if fmt not in BN_FORMATS:
        raise ValueError(f"unknown network format {fmt!r}; expected one of {BN_FORMATS}")
    handle, path = tempfile.mkstemp(suffix=f".{fmt}")
    os.close(handle)
    try:
        writers[fmt](network.to_pgmpy()).write(path)
        with open(path, encoding="utf-8") as f:
            text = f.read()
    finally:
        os.unlink(path)
    return _exact_xdsl(text, _chance_only(network)) if fmt == "xdsl" else text


def _exact_xdsl(text: str, network: ChanceNetwork) -> str:
    """pgmpy's XDSL with every table written again to full precision (its writer keeps 16 decimal places,
    which is fewer digits than a double has below 0.1).  XDSL lists a table with the node's own states
    fastest and the parents in their listed order, the last fastest: ``moveaxis(cpt, 0, -1)`` flattened."""
    import re

    import numpy as np

    def exact(match: re.Match) -> str:
        table = np.moveaxis(network.variable(match.group(2)).cpt, 0, -1).ravel()
        return match.group(1) + " ".join(_number(x) for x in table) + match.group(3)

    return re.sub(r'(<cpt id="([^"]+)">(?:(?!</cpt>).)*?<probabilities>)[^<]*(</probabilities>)', exact, text,
                  flags=re.DOTALL)


def _decision_parents(diagram: InfluenceDiagram) -> dict[str, list[str]]:
    """Each decision's information parents with the no-forgetting arcs explicit.

    What it and every earlier decision observe, then every earlier decision.
    """
    out: dict[str, list[str]] = {}
    seen: list[str] = []
    earlier: list[str] = []
    for d in diagram.decisions:
        seen += [x for x in d.observes if x not in seen]
        out[d.name] = [*seen, *earlier]
        earlier.append(d.name)
    return out


def to_bifxml(diagram: InfluenceDiagram, name: str = "sensorplan") -> str:
    """The whole diagram as BIFXML 0.3 with ``nature``, ``decision`` and ``utility`` variables.

    Tables list the GIVEN variables slowest first and the FOR variable fastest.
    """
    import numpy as np

    net = diagram.network
    lines = ['<?xml version="1.0" encoding="UTF-8"?>', '<BIF VERSION="0.3">', "<NETWORK>",
             f"<NAME>{escape(name)}</NAME>"]

    def variable(kind: str, var: str, outcomes) -> None:
        lines.append(f'<VARIABLE TYPE="{kind}">')
        lines.append(f"\t<NAME>{escape(var)}</NAME>")
        lines.extend(f"\t<OUTCOME>{escape(o)}</OUTCOME>" for o in outcomes)
        lines.append("</VARIABLE>")

    for v in diagram.chance_variables:
        variable("nature", v, net.states(v))
    for d in diagram.decisions:
        variable("decision", d.name, d.actions)
    for u in diagram.utilities:
        variable("utility", u.name, ["0"])

    def definition(var: str, given, table: np.ndarray | None) -> None:
        lines.append("<DEFINITION>")
        lines.append(f"\t<FOR>{escape(var)}</FOR>")
        lines.extend(f"\t<GIVEN>{escape(g)}</GIVEN>" for g in given)
        if table is not None:
            lines.append("\t<TABLE>" + " ".join(_number(x) for x in table.ravel()) + "</TABLE>")
        lines.append("</DEFINITION>")

    for v in diagram.chance_variables:
        cv = net.variable(v)
        definition(v, cv.parents, np.moveaxis(cv.cpt, 0, -1))
    for decision, parents in _decision_parents(diagram).items():
        definition(decision, parents, None)
    for u in diagram.utilities:
        definition(u.name, u.parents, u.table)
    lines += ["</NETWORK>", "</BIF>"]
    return "\n".join(lines) + "\n"


def _quoted(names) -> str:
    return " ".join(f'"{n}"' for n in names)


def _nested(table: np.ndarray, indent: str) -> str:
    """Hugin's data layout: parentheses per parent axis, the last axis innermost."""
    import numpy as np

    if table.ndim <= 1:
        return "(" + " ".join(_number(x) for x in np.atleast_1d(table)) + ")"
    inner = [_nested(t, indent + " ") for t in table]
    return "(" + ("\n" + indent + " ").join(inner) + ")"


def _hugin_chance(net: ChanceNetwork, names) -> tuple[list[str], list[str]]:
    """The Hugin NET node and potential blocks of the chance variables ``names``, every number to full
    precision (``repr``), so that a table read back is the table written."""
    import numpy as np

    nodes, potentials = [], []
    for v in names:
        nodes += [f"node {v}", "{", f'    label = "{v}";', f"    states = ({_quoted(net.states(v))});", "}", ""]
        cv = net.variable(v)
        head = f"potential ({v} | {' '.join(cv.parents)})" if cv.parents else f"potential ({v})"
        potentials += [head, "{", f"    data = {_nested(np.moveaxis(cv.cpt, 0, -1), '           ')};", "}", ""]
    return nodes, potentials


def _chance_only(network: ChanceNetwork) -> ChanceNetwork:
    """``network`` with each decision a chance variable depends on as a uniform root, as pgmpy has it."""
    import numpy as np

    from .chance import ChanceVariable
    from .network import ChanceNetwork

    used = {p for v in network.variables for p in network.parents(v)} & set(network.interventions)
    if not used:
        return network
    roots = []
    for name in network.interventions:
        if name in used:
            actions = network.states(name)
            roots.append(ChanceVariable.root(name, actions, np.full(len(actions), 1.0 / len(actions))))
    return ChanceNetwork([*roots, *(network.variable(v) for v in network.variables)])


def bn_net(network: ChanceNetwork) -> str:
    """The chance part in the Hugin NET language, ours rather than pgmpy's writer (which keeps 8 decimals)."""
    network = _chance_only(network)
    nodes, potentials = _hugin_chance(network, network.variables)
    return "\n".join(["net", "{", "}", "", *nodes, *potentials])


def to_hugin_net(diagram: InfluenceDiagram) -> str:
    """The whole diagram in the Hugin NET language."""
    net = diagram.network
    lines = ["net", "{", "}", ""]
    nodes, potentials = _hugin_chance(net, diagram.chance_variables)
    lines += nodes
    for d in diagram.decisions:
        lines += [f"decision {d.name}", "{", f'    label = "{d.name}";', f"    states = ({_quoted(d.actions)});",
                  "}", ""]
    for u in diagram.utilities:
        lines += [f"utility {u.name}", "{", f'    label = "{u.name}";', "}", ""]
    lines += potentials
    for decision, parents in _decision_parents(diagram).items():
        head = f"potential ({decision} | {' '.join(parents)})" if parents else f"potential ({decision})"
        lines += [head, "{", "}", ""]
    for u in diagram.utilities:
        lines += [f"potential ({u.name} | {' '.join(u.parents)})", "{",
                  f"    data = {_nested(u.table, '           ')};", "}", ""]
    return "\n".join(lines)


def diagram_text(diagram: InfluenceDiagram, fmt: str, name: str = "sensorplan") -> str:
    """``diagram`` in any of :data:`FORMATS`."""
    if fmt == "id-bifxml":
        return to_bifxml(diagram, name)
    if fmt == "id-net":
        return to_hugin_net(diagram)
    return bn_text(diagram.network, fmt)
