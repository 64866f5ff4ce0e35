"""A task's world variables from a network file or bnlearn: values against pyAgrum, every format, and bad files."""

import gzip
import os
import warnings

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from sensorplan.descriptions.compile import State, compile_task
from sensorplan.descriptions.errors import DescriptionError
from sensorplan.descriptions.evidence import hard_evidence, virtual_evidence
from sensorplan.descriptions.loader import load
from sensorplan.descriptions.networks import MAX_NETWORK_BYTES, NetworkError, bnlearn_names, read_network
from sensorplan.influence import engines

TASK = '''%aa treat wait
%r positive negative
%%
sensor "machine" {{ 1 "stime" }}
task "clinic" {{
    network "{network}"
    modules {{ probe }}
    actuator_actions {{ treat wait }}
    delta = "0.01"
    utilities {{
        U( treat , {hypothesis} = {yes} ) = "80"   U( treat , {hypothesis} = {no} ) = "-20"
        U( wait , {hypothesis} = {yes} ) = "0"     U( wait , {hypothesis} = {no} ) = "0"
    }}
{extra}}}
mmodel "probe" {{
    reports {{ positive negative }}
    world_states {{ {hypothesis} = {yes} {hypothesis} = {no} }}
    probs {{
        P( positive | {hypothesis} = {yes} ) = "0.9"  P( negative | {hypothesis} = {yes} ) = "0.1"
        P( positive | {hypothesis} = {no} ) = "0.2"   P( negative | {hypothesis} = {no} ) = "0.8"
    }}
}}
'''


def task_file(folder, network="bnlearn:asia", hypothesis="either", yes="yes", no="no", extra=""):
    path = folder / "clinic.desc"
    path.write_text(TASK.format(network=network, hypothesis=hypothesis, yes=yes, no=no, extra=extra))
    return path


def problems(path, trust=False):
    with pytest.raises(DescriptionError) as caught:
        load([path], trust=trust)
    return [str(p) for p in caught.value.problems]


def _bif_text(name):
    import pgmpy

    folder = os.path.join(os.path.dirname(pgmpy.__file__), "utils", "example_models")
    with gzip.open(os.path.join(folder, f"{name}.bif.gz")) as f:
        return f.read().decode()


@pytest.mark.parametrize("name, hypothesis, evidence", [
    ("asia", "either", {"dysp": "yes", "smoke": "no"}),
    ("alarm", "HYPOVOLEMIA", {"BP": "LOW", "HR": "HIGH"}),
    ("insurance", "GoodStudent", {"Age": "Adolescent", "DrivQuality": "Poor"}),
])
def test_bnlearn_posteriors_and_p_e_agree_with_pyagrum(tmp_path, name, hypothesis, evidence):
    gum = pytest.importorskip("pyagrum")
    from pgmpy.readwrite import BIFReader, XMLBIFWriter

    # pyAgrum's BIF reader refuses state names such as Asy/Patch; it reads the same network as BIFXML.
    XMLBIFWriter(BIFReader(string=_bif_text(name)).get_model()).write(str(tmp_path / f"{name}.bifxml"))
    bn = gum.loadBN(str(tmp_path / f"{name}.bifxml"))
    d = load([task_file(tmp_path, f"bnlearn:{name}", hypothesis, *_two(bn, hypothesis))])
    grouping = d.variables(d.task("clinic"))
    findings = tuple(hard_evidence(grouping, "clinic", v, s) for v, s in evidence.items())
    problem = compile_task(d, "clinic", State(findings=findings), engine="pgmpy").problem
    inference = gum.LazyPropagation(bn)
    inference.setEvidence(evidence)
    inference.makeInference()
    # As BIFXML: pyAgrum reads a BIF file's numbers in single precision (asia's P(e) = 0.1595666 comes out
    # 0.15956660894741725 from its .bif).
    assert engines.evidence_probability(problem, "pgmpy") == pytest.approx(inference.evidenceProbability(),
                                                                            rel=1e-9)
    assert engines.evidence_probability(problem, "pgmpy") == pytest.approx(
        engines.evidence_probability(problem, "fast") if problem.joint_entries <= 2**16 else
        engines.evidence_probability(problem, "pgmpy"), rel=1e-12)
    ours = engines.beliefs(problem, "pgmpy")
    for variable in grouping.variables:
        theirs = inference.posterior(variable.name)
        labels = list(bn.variable(variable.name).labels())
        expected = [theirs[labels.index(label)] for label in variable.labels]
        np.testing.assert_allclose(ours[variable.name], expected, atol=1e-9)


def test_child_whose_states_are_not_names_agrees_between_the_engines(tmp_path):
    d = load([task_file(tmp_path, "bnlearn:child", "GruntingReport", "yes", "no")])
    grouping = d.variables(d.task("clinic"))
    findings = (hard_evidence(grouping, "clinic", "LowerBodyO2", "<5"),
                hard_evidence(grouping, "clinic", "CO2Report", ">=7.5"),
                virtual_evidence(grouping, "clinic", "Disease", [("Lung", 0.9), ("TGA", 0.3), ("Fallot", 0.1)]))
    problem = compile_task(d, "clinic", State(findings=findings), engine="pgmpy").problem
    from sensorplan.influence.limits import TooLarge

    with pytest.raises(TooLarge, match="needs 1007769600 table entries"):  # sized first, refused with its size
        engines.posterior(problem, ["Disease", "Age"], "fast")  # the dense joint; its beliefs come from a tree
    from pgmpy.inference import VariableElimination
    from pgmpy.utils import get_example_model

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = get_example_model("child")
    hard = VariableElimination(model).query(["Disease"], evidence={"LowerBodyO2": "<5", "CO2Report": ">=7.5"},
                                            show_progress=False)
    names = list(hard.state_names["Disease"])
    soft = np.array([{"Lung": 0.9, "TGA": 0.3, "Fallot": 0.1}.get(n, 0.0) for n in names]) * hard.values
    labels = [v for v in grouping.variables if v.name == "Disease"][0].labels
    for engine in ("pgmpy", "fast"):
        ours = engines.beliefs(problem, engine)["Disease"]
        np.testing.assert_allclose(ours, [soft[names.index(label)] / soft.sum() for label in labels], atol=1e-12)


def test_asia_by_enumeration_to_every_digit(tmp_path):
    d = load([task_file(tmp_path)])
    grouping = d.variables(d.task("clinic"))
    findings = (hard_evidence(grouping, "clinic", "dysp", "yes"), hard_evidence(grouping, "clinic", "smoke", "no"))
    problem = compile_task(d, "clinic", State(findings=findings)).problem
    for engine in ("fast", "pgmpy"):
        assert engines.evidence_probability(problem, engine) == pytest.approx(0.1595666, abs=1e-15)


def _two(bn, hypothesis):
    labels = list(bn.variable(hypothesis).labels())
    quote = (lambda s: s if s.isidentifier() else f'"{s}"')
    if len(labels) == 2:
        return quote(labels[0]), quote(labels[1])
    pytest.skip("the shared task file gives utilities to two states")


def test_a_hypothesis_of_several_states_is_written_with_quotes_where_they_are_not_names(tmp_path):
    path = tmp_path / "child.desc"
    path.write_text(TASK.format(network="bnlearn:child", hypothesis="LowerBodyO2", yes='"<5"', no='"5-12"',
                                extra="")
                    .replace('U( treat , LowerBodyO2 = "<5" ) = "80"',
                             'U( treat , LowerBodyO2 = "<5" ) = "80" U( treat , LowerBodyO2 = "12+" ) = "1"')
                    .replace('U( wait , LowerBodyO2 = "<5" ) = "0"',
                             'U( wait , LowerBodyO2 = "<5" ) = "0" U( wait , LowerBodyO2 = "12+" ) = "0"')
                    .replace('{ LowerBodyO2 = "<5" LowerBodyO2 = "5-12" }',
                             '{ LowerBodyO2 = "<5" LowerBodyO2 = "5-12" LowerBodyO2 = "12+" }')
                    .replace('P( negative | LowerBodyO2 = "5-12" ) = "0.8"',
                             'P( negative | LowerBodyO2 = "5-12" ) = "0.8" P( positive | LowerBodyO2 = "12+" ) = "0"'
                             ' P( negative | LowerBodyO2 = "12+" ) = "1"'))
    d = load([path])
    (v,) = [v for v in d.variables(d.task("clinic")).variables if v.name == "LowerBodyO2"]
    assert v.labels == ("<5", "5-12", "12+")
    assert all(z in (label, f"LowerBodyO2={label}") for z, label in zip(v.states, v.labels))


@pytest.mark.parametrize("ending", [".bif", ".xmlbif", ".bifxml", ".xdsl", ".net", ".bif.gz"])
def test_every_format_gives_the_same_values_as_the_network_it_was_written_from(tmp_path, ending):
    from pgmpy.readwrite import BIFWriter, NETWriter, XDSLWriter, XMLBIFWriter
    from pgmpy.utils import get_example_model

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = get_example_model("asia")
    target = tmp_path / f"asia{ending}"
    plain = tmp_path / ("asia.bif" if ending == ".bif.gz" else target.name)
    {".bif": lambda: BIFWriter(model).write(str(plain)), ".bif.gz": lambda: BIFWriter(model).write(str(plain)),
     ".xmlbif": lambda: XMLBIFWriter(model).write(str(plain)),
     ".bifxml": lambda: XMLBIFWriter(model).write(str(plain)),
     ".xdsl": lambda: XDSLWriter(model).write(str(plain)), ".net": lambda: NETWriter(model).write(str(plain))
     }[ending]()
    if ending.endswith(".gz"):
        target.write_bytes(gzip.compress(plain.read_bytes()))
    (tmp_path / "b").mkdir()
    bnlearn = load([task_file(tmp_path / "b", "bnlearn:asia")])
    mine = load([task_file(tmp_path, target.name)])
    evidence = lambda d: State(findings=(hard_evidence(d.variables(d.task("clinic")), "clinic", "dysp", "yes"),))
    want = engines.beliefs(compile_task(bnlearn, "clinic", evidence(bnlearn)).problem)
    got = engines.beliefs(compile_task(mine, "clinic", evidence(mine)).problem)
    for name, p in want.items():
        np.testing.assert_allclose(got[name], p, atol=1e-15 if ending != ".net" else 1e-7)


@pytest.mark.parametrize("network, message", [
    ("bnlearn:asai", "bnlearn has no network 'asai'; did you mean asia?"),
    ("missing.bif", "'missing.bif': cannot be read"),
    ("asia.txt", "the format is known by the file name's ending"),
    ("../outside.bif", "outside the description file's folder"),
    ("", 'network "": name a network file'),
])
def test_a_network_that_cannot_be_read_is_refused_at_its_line(tmp_path, network, message):
    (tmp_path / "outside.bif").write_text(_bif_text("asia"))
    (tmp_path / "in").mkdir()
    found = problems(task_file(tmp_path / "in", network))
    assert len(found) == 1 and message in found[0] and found[0].startswith(str(tmp_path / "in" / "clinic.desc") + ":6:")


def test_a_trusted_description_file_may_read_a_network_outside_its_folder(tmp_path):
    (tmp_path / "outside.bif").write_text(_bif_text("asia"))
    (tmp_path / "in").mkdir()
    d = load([task_file(tmp_path / "in", "../outside.bif")], trust=True)
    assert "either" in {v.name for v in d.variables(d.task("clinic")).variables}


@pytest.mark.parametrize("change, message", [
    (lambda t: t.replace("0.5, 0.5", "0.5, 0.6"), "P(smoke) sums to 1.1; each column of a table must sum to 1"),
    (lambda t: t.replace("(yes) 0.05, 0.95;", ""), "P(tub | asia=yes) is missing"),
    (lambda t: t.replace("probability ( asia ) {", "probability ( asia {"), "does not parse as BIF"),
    (lambda t: t.replace("0.5, 0.5", "nan, 0.5"), "does not parse as BIF"),
    (lambda t: t.replace("0.5, 0.5", "-0.5, 1.5"), "must be non-negative"),
    (lambda t: t.replace("{ yes, no }", "{ yes, yes }", 1), "does not parse as BIF"),
    (lambda t: "", "does not parse as BIF"),
    (lambda t: "\x00" * 100, "has no variables"),
])
def test_a_bad_network_file_is_refused_naming_the_file_and_the_variable(tmp_path, change, message):
    (tmp_path / "asia.bif").write_text(change(_bif_text("asia")))
    found = problems(task_file(tmp_path, "asia.bif"))
    assert len(found) == 1 and message in found[0] and "'asia.bif'" in found[0], found


def test_xml_with_a_document_type_is_refused_before_it_is_parsed(tmp_path):
    laughs = ('<?xml version="1.0"?><!DOCTYPE lolz [<!ENTITY lol "lol"><!ENTITY lol2 "&lol;&lol;&lol;">]>'
              "<BIF><NETWORK><NAME>&lol2;</NAME></NETWORK></BIF>")
    (tmp_path / "bomb.xmlbif").write_text(laughs)
    (found,) = problems(task_file(tmp_path, "bomb.xmlbif"))
    assert "declares a document type or entities" in found


def test_a_network_file_over_the_size_limit_is_refused_before_it_is_read(tmp_path):
    with open(tmp_path / "huge.bif", "wb") as f:
        f.truncate(MAX_NETWORK_BYTES + 1)
    (found,) = problems(task_file(tmp_path, "huge.bif"))
    assert "limited to" in found


def test_a_fifo_is_refused_and_never_waited_for(tmp_path):
    os.mkfifo(tmp_path / "pipe.bif")
    (found,) = problems(task_file(tmp_path, "pipe.bif"))
    assert "FIFO" in found


@pytest.mark.parametrize("extra, hypothesis, message", [
    ('    variables { either { a b } }\n', "either", "variable 'either' is also in the network"),
    ('    priors { P( smoke = yes ) = "0.3" P( smoke = no ) = "0.7" }\n', "either",
     "the network gives variable 'smoke' its table; a prior for it here conflicts with the file"),
])
def test_a_task_that_conflicts_with_its_network_is_refused_at_the_conflict(tmp_path, extra, hypothesis, message):
    found = problems(task_file(tmp_path, extra=extra, hypothesis=hypothesis))
    assert any(message in f for f in found), found


def test_an_ambiguous_state_must_be_qualified_and_a_wrong_qualifier_gets_a_suggestion(tmp_path):
    path = task_file(tmp_path)
    path.write_text(path.read_text().replace("U( treat , either = yes )", "U( treat , yes )"))
    (found,) = problems(path)
    assert "'yes' is a state of 8 variables" in found and "e.g. asia = yes" in found
    path.write_text(path.read_text().replace("U( treat , yes )", "U( treat , eithr = yes )"))
    (found,) = problems(path)
    assert "it has no variable 'eithr'" in found and "did you mean either?" in found
    path.write_text(path.read_text().replace("U( treat , eithr = yes )", "U( treat , either = yse )"))
    (found,) = problems(path)
    assert "'yse' is not a state of variable 'either'" in found


def test_own_variables_may_depend_on_the_networks(tmp_path):
    extra = ('    variables { season { winter summer } }\n'
             '    priors { P( winter ) = "0.4" P( summer ) = "0.6" }\n')
    path = task_file(tmp_path, extra=extra)
    path.write_text("%ws winter summer\n" + path.read_text())
    d = load([path])
    names = [v.name for v in d.variables(d.task("clinic")).variables]
    assert names[0] == "season" and "either" in names
    assert compile_task(d, "clinic").priors["winter"] == pytest.approx(0.4)


def test_a_qualified_state_needs_declared_variables(tmp_path):
    from sensorplan.descriptions.loader import library_files

    text = "".join(open(p).read() for p in library_files("lottery") if p.name == "lottery.desc")
    path = tmp_path / "lottery.desc"
    path.write_text(text.replace("U( L1 , mood_good )", "U( L1 , mood = mood_good )"))
    found = problems(path)
    assert any("the task declares no variables" in f for f in found), found


@settings(max_examples=80, deadline=None)
@given(st.lists(st.lists(st.sampled_from(["yes", "no", "a", "b", "0-3", "<5"]), min_size=1, max_size=4, unique=True),
                min_size=1, max_size=5))
def test_every_state_gets_one_name_unique_across_the_task_and_each_resolves_back(labels):
    from sensorplan.descriptions.model import Location, Name
    from sensorplan.descriptions.qualified import _Naming

    naming = _Naming.of("t", {f"v{i}": tuple(states) for i, states in enumerate(labels)})
    names = list(naming.known.values())
    assert len(set(names)) == len(names)
    for (variable, state), known in naming.known.items():
        problems_found: list = []
        written = Name(f"{variable}={state}", Location("f", 1, 1), variable=variable)
        assert naming.resolve(written, problems_found).text == known and not problems_found


def test_the_shipped_bnlearn_networks_are_listed():
    assert {"asia", "alarm", "child", "hailfinder", "pathfinder", "munin"} <= set(bnlearn_names())


def test_reading_bnlearn_by_name_gives_parents_before_children():
    net = read_network("bnlearn:asia", ".", False)
    seen = set()
    for v in net.variables:
        assert set(v.parents) <= seen
        seen.add(v.name)
    with pytest.raises(NetworkError):
        read_network("bnlearn:nothing", ".", False)


OBSERVED = '''%aa treat wait
%%
sensor "m" { 1 "stime" }
task "clinic" {
    network "bnlearn:asia"
    modules { film }
    actuator_actions { treat wait }
    delta = "0.01"
    utilities { U( treat , either = yes ) = "80"   U( treat , either = no ) = "-20"
                U( wait , either = yes ) = "0"     U( wait , either = no ) = "0" }
}
mmodel "film" { observes { VARIABLE } EXTRA }
'''


def test_a_perfect_observation_reports_its_variables_states_exactly(tmp_path):
    path = tmp_path / "o.desc"
    path.write_text(OBSERVED.replace("VARIABLE", "xray").replace("EXTRA", ""))
    d = load([path])
    film = d.models["film"]
    assert film.report_names() == ("yes", "no") and film.state_names() == ("xray=yes", "xray=no")
    from sensorplan.descriptions.compile import model_action

    action = model_action(d, compile_task(d, "clinic"), "film")
    assert action.likelihood.tolist() == [[1.0, 0.0], [0.0, 1.0]]


@pytest.mark.parametrize("variable, extra, message", [
    ("xrya", "", "observes 'xrya', which is not a variable of task 'clinic'; did you mean xray?"),
    ("xray", "reports { a b }", "observes a variable, which gives its reports, world states and table; remove its "
                                "'reports' block"),
])
def test_a_bad_observation_is_refused_at_its_place(tmp_path, variable, extra, message):
    path = tmp_path / "o.desc"
    path.write_text(OBSERVED.replace("VARIABLE", variable).replace("EXTRA", extra))
    found = problems(path)
    assert any(message in f for f in found), found
