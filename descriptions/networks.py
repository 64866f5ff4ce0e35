"""Reading a task's network file: the world variables and their tables from a model that already exists.

``network "FILE"`` in a task names a Bayesian network, a path relative to the
description file (BIF, XMLBIF or pyAgrum's BIFXML, GeNIe's XDSL, Hugin's NET, each
read with pgmpy's reader), or ``bnlearn:NAME``, a network of the bnlearn
repository that pgmpy ships.  What is read is checked as a description file is:
the file is opened once, must be a regular file of bounded size, and a path
outside the description file's folder is read only from a trusted file; a table
that does not sum to 1, a missing parent combination, a name that cannot be
written in a description, or a network too large to hold is refused, naming the
file and the variable.  XML with a document type (entity expansion) is refused
before it is parsed.

>>> net = read_network("bnlearn:asia", ".", True)
>>> [v.name for v in net.variables][:3], net.variables[0].states
(['asia', 'smoke', 'tub'], ('yes', 'no'))
"""

from __future__ import annotations

import functools
import gzip
import math
import re
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path

import numpy as np

from sensorplan.influence.limits import PROBABILITY_TOLERANCE

from .errors import DescriptionError, clip, listing, shown
from .source import read_source
from .suggestions import nearest

#: The largest network file read, in bytes (after decompression): pathfinder, the largest network of the
#: bnlearn repository that is discrete, is 1.6 MB.
MAX_NETWORK_BYTES = 32 * 2**20
#: The most table entries a network may hold together.
MAX_NETWORK_ENTRIES = 5_000_000
#: The formats by file name ending, each read by the pgmpy reader named.
FORMATS = {".bif": "BIFReader", ".xmlbif": "XMLBIFReader", ".bifxml": "XMLBIFReader", ".xml": "XMLBIFReader",
           ".xdsl": "XDSLReader", ".net": "NETReader"}
BNLEARN = "bnlearn:"
_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


class NetworkError(ValueError):
    """A network file that cannot be used; the message says which file and what is wrong."""


@dataclass(frozen=True)
class NetworkVariable:
    """A variable of a network file: its states as the file names them, its parents and its table.

    ``cpt[x, p_1, ..., p_k]`` = P(variable = x | parents), pgmpy's layout.
    """

    name: str
    states: tuple[str, ...]
    parents: tuple[str, ...]
    cpt: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class Network:
    """The variables of a network file, parents before children."""

    source: str
    variables: tuple[NetworkVariable, ...]


def bnlearn_names() -> tuple[str, ...]:
    """The discrete bnlearn networks pgmpy ships (``asia``, ``alarm``, ..., ``pathfinder``, ``munin``)."""
    folder = files("pgmpy").joinpath("utils", "example_models")
    return tuple(sorted(p.name[:-len(".bif.gz")] for p in folder.iterdir() if p.name.endswith(".bif.gz")))


def _bnlearn(name: str) -> tuple[str, str]:
    names = bnlearn_names()
    if name not in names:
        close = nearest(name, list(names))
        raise NetworkError(f"bnlearn has no network {shown(name)}; " + (f"did you mean {close}?" if close else
                                                                          f"pgmpy ships {listing(names, 40)}"))
    path = files("pgmpy").joinpath("utils", "example_models", f"{name}.bif.gz")
    with path.open("rb") as raw, gzip.open(raw) as unpacked:
        data = unpacked.read(MAX_NETWORK_BYTES + 1)
    return data.decode("utf-8"), ".bif"


def _file(written: str, folder: Path, trusted: bool) -> tuple[str, str]:
    path = (folder / written)
    try:
        inside = path.resolve().is_relative_to(folder.resolve())
    except (OSError, RuntimeError, ValueError) as exc:
        raise NetworkError(f"{shown(written)} cannot be resolved: {exc}") from None
    if not inside and not trusted:
        raise NetworkError(f"{shown(written)} is outside the description file's folder; a network outside it is "
                           "read only from a trusted description file (--trust)")
    suffixes = "".join(path.suffixes[-2:]).lower()
    compressed = suffixes.endswith(".gz")
    ending = path.suffixes[-2].lower() if compressed and len(path.suffixes) > 1 else path.suffix.lower()
    if ending not in FORMATS:
        raise NetworkError(f"{shown(written)}: the format is known by the file name's ending; expected one of "
                           f"{', '.join(FORMATS)} (optionally .gz)")

    try:
        if compressed:
            with open(path, "rb") as raw, gzip.open(raw) as unpacked:
                data = unpacked.read(MAX_NETWORK_BYTES + 1)
            if len(data) > MAX_NETWORK_BYTES:
                raise NetworkError(f"{shown(written)} unpacks to over {MAX_NETWORK_BYTES} bytes; network files "
                                   f"are limited to {MAX_NETWORK_BYTES // 2**20} MiB")
            text = data.decode("utf-8")
        else:
            text = read_source(path, MAX_NETWORK_BYTES).text
    except DescriptionError as exc:
        raise NetworkError(f"{shown(written)}: " + "; ".join(p.message for p in exc.problems)) from None
    except (OSError, EOFError, gzip.BadGzipFile, UnicodeDecodeError) as exc:
        raise NetworkError(f"{shown(written)} cannot be read: {clip(str(exc))}") from None
    return text, ending


@dataclass(frozen=True)
class NetworkText:
    """A network file as read once: its text and the format its name's ending says."""

    text: str
    ending: str


def network_text(written: str, folder: str | Path, trusted: bool) -> NetworkText:
    """The text of the network ``written`` names (a path relative to ``folder``, or ``bnlearn:NAME``).

    ``trusted``: whether the description file that names it may read files outside its folder.
    A :class:`NetworkError` says what is wrong.
    """
    if written.startswith(BNLEARN):
        text, ending = _bnlearn(written[len(BNLEARN):].strip())
    else:
        text, ending = _file(written, Path(folder), trusted)
    if len(text) > MAX_NETWORK_BYTES:
        raise NetworkError(f"{shown(written)} is over {MAX_NETWORK_BYTES} bytes; network files are limited to "
                           f"{MAX_NETWORK_BYTES // 2**20} MiB")
    return NetworkText(text, ending)


def parse_network(written: str, read: NetworkText) -> Network:
    """The network of a text read (:func:`network_text`), parsed with pgmpy's reader and checked."""
    return Network(written, _variables(written, _parsed(written, read.text, read.ending)))


def read_network(written: str, folder: str | Path, trusted: bool) -> Network:
    """The network ``written`` names, read (:func:`network_text`) and parsed (:func:`parse_network`)."""
    return parse_network(written, network_text(written, folder, trusted))


@functools.cache
def _bif_reader() -> type:
    """pgmpy's BIF reader with its grammar built once a process rather than once a file: the grammar is
    the same for every file, and building it (pyparsing's words over every Unicode letter) takes about a
    second, ten times what reading alarm takes."""
    from pgmpy.readwrite import BIFReader

    variable, probability = BIFReader.get_variable_grammar(None), BIFReader.get_probability_grammar(None)

    class Reader(BIFReader):
        def get_variable_grammar(self):
            return variable

        def get_probability_grammar(self):
            return probability

    return Reader


def _parsed(written: str, text: str, ending: str):
    reader = FORMATS[ending]
    if reader != "BIFReader" and re.search(r"<!\s*(DOCTYPE|ENTITY)", text[:1 << 16], re.IGNORECASE):
        raise NetworkError(f"{shown(written)} declares a document type or entities, which a network file needs "
                           "none of; remove the <!DOCTYPE ...> line")
    import logging
    import warnings

    from pgmpy import readwrite

    quiet = logging.getLogger("pgmpy")
    level = quiet.level
    quiet.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            kind = _bif_reader() if reader == "BIFReader" else getattr(readwrite, reader)
            model = kind(string=text).get_model()
    except (RecursionError, MemoryError):
        raise NetworkError(f"{shown(written)} is too deeply nested or too large to read as {reader[:-6]}") from None
    except Exception as exc:  # a reader's own failure on a malformed file, of whatever kind
        raise NetworkError(f"{shown(written)} does not parse as {reader[:-6]}: "
                           f"{clip(str(exc) or type(exc).__name__)}") from None
    finally:
        quiet.setLevel(level)
    return model


def _variables(written: str, model) -> tuple[NetworkVariable, ...]:
    import networkx as nx

    cpds = {cpd.variable: cpd for cpd in model.get_cpds()}
    nodes = list(nx.topological_sort(model)) if len(model.nodes()) else []
    if not nodes:
        raise NetworkError(f"{shown(written)} has no variables")
    entries = 0
    out = []
    for name in nodes:
        where = f"{shown(written)}: variable {shown(str(name))}"
        if not isinstance(name, str) or not _IDENTIFIER.match(name):
            raise NetworkError(f"{where}: a variable's name must be an identifier (letters, digits and _) to be "
                               "named in a description")
        cpd = cpds.get(name)
        if cpd is None:
            raise NetworkError(f"{where} has no probability table")
        states = tuple(str(s) for s in cpd.state_names[name])
        if len(set(states)) != len(states) or not states:
            raise NetworkError(f"{where}: its states {listing(states)} are not distinct")
        bad = next((s for s in states if s.startswith(name + "=") or not s.strip() or s != s.strip()
                    or not s.isprintable()), None)
        if bad is not None:
            raise NetworkError(f"{where}: the state {shown(bad)} is empty, starts with its variable's name and '=', "
                               "or holds a control character or a space at an end; rename it")
        parents = tuple(str(p) for p in cpd.variables[1:])
        if set(parents) != set(model.get_parents(name)):
            raise NetworkError(f"{where}: its table is conditioned on {listing(parents) or 'nothing'}, but its "
                               f"parents are {listing(map(str, model.get_parents(name))) or 'none'}")
        shape = (len(states), *(len(cpds[p].state_names[p]) if p in cpds else 0 for p in parents))
        entries += math.prod(shape)
        if entries > MAX_NETWORK_ENTRIES:
            raise NetworkError(f"{shown(written)} holds over {MAX_NETWORK_ENTRIES} table entries (at variable "
                               f"{name}); networks are limited to that many")
        values = np.asarray(cpd.get_values(), dtype=float)
        if values.size != math.prod(shape):
            raise NetworkError(f"{where}: its table has {values.size} entries; {len(states)} states times the "
                               f"parents' combinations make {math.prod(shape)}")
        table = values.reshape(shape)
        _check_table(where, name, table, parents, cpds)
        out.append(NetworkVariable(name, states, parents, table))
    return tuple(out)


def _check_table(where: str, name: str, table: np.ndarray, parents: tuple[str, ...], cpds) -> None:
    if not np.all(np.isfinite(table)) or table.min() < -PROBABILITY_TOLERANCE:
        raise NetworkError(f"{where}: its table holds a negative, NaN or infinite entry")
    sums = table.sum(axis=0)
    off = np.abs(sums - 1.0) > PROBABILITY_TOLERANCE
    if np.any(off):
        column = tuple(int(i) for i in np.argwhere(off)[0])
        given = ", ".join(f"{p}={cpds[p].state_names[p][k]}" for p, k in zip(parents, column))
        total = float(sums[column]) if column else float(sums)
        what = "is missing" if total == 0.0 else f"sums to {total:.10g}"
        raise NetworkError(f"{where}: P({name}" + (f" | {given}" if given else "")
                           + f") {what}; each column of a table must sum to 1")
