"""One input, one verdict: on 50 borderline description sets, every command exits as ``check`` does, 0 for
all or 2 for all (never 1), and what ``check`` refuses it refuses at FILE:LINE:COL."""

import re

import pytest

from sensorplan.descriptions.loader import library_files
from support.cli import run_cli

LOTTERY = {p.name: p.read_text() for p in library_files("lottery")}
GOOD = 'P( mood_good ) = "0.7"'
BAD = 'P( mood_bad )  = "0.3"'
HAPPY = 'P( happy | mood_good ) = "0.8"     # table 2.1'
ANGRY = 'P( angry | mood_good ) = "0.2"'
SAYS = 'P( says_good | mood_good ) = "1.0"'
SAYS_NOT = 'P( says_bad | mood_good )  = "0.0"'
U_L2 = 'U( L2 , mood_good ) = "0.4 * (500 - 100) + 0.6 * (10 - 100)"'
U_L1 = 'U( L1 , mood_good ) = "0.5 * (100 - 10) + 0.5 * (20 - 10)"'
DELTA = 'delta = "1.0"'
COST = 'sensor "phone" { 1 "stime" }'
ASKS = "asks { phone = 1 }"


def _u(value):
    return [("lottery.desc", U_L2, f'U( L2 , mood_good ) = "{value}"')]


#: name: (substitutions (file, old, new), whether every command accepts it)
CASES = {
    "prior 7e-7 over": ([("lottery.desc", GOOD, 'P( mood_good ) = "0.7000007"')], True),
    "prior 9e-7 over": ([("lottery.desc", GOOD, 'P( mood_good ) = "0.7000009"')], True),
    "prior 2e-6 over": ([("lottery.desc", GOOD, 'P( mood_good ) = "0.700002"')], False),
    "prior 5e-7 under": ([("lottery.desc", GOOD, 'P( mood_good ) = "0.6999995"')], True),
    "prior 2e-6 under": ([("lottery.desc", GOOD, 'P( mood_good ) = "0.699998"')], False),
    "priors 1/3 to seven digits": ([("lottery.desc", GOOD, 'P( mood_good ) = "0.6666667"'),
                                    ("lottery.desc", BAD, 'P( mood_bad )  = "0.3333333"')], True),
    "prior slightly negative": ([("lottery.desc", GOOD, 'P( mood_good ) = "1.0000005"'),
                                 ("lottery.desc", BAD, 'P( mood_bad )  = "-0.0000005"')], True),
    "prior negative": ([("lottery.desc", GOOD, 'P( mood_good ) = "1.000002"'),
                        ("lottery.desc", BAD, 'P( mood_bad )  = "-0.000002"')], False),
    "prior as 7e-1": ([("lottery.desc", GOOD, 'P( mood_good ) = "7e-1"')], True),
    "prior as a fraction": ([("lottery.desc", GOOD, 'P( mood_good ) = "7/10"')], True),
    "prior over 1": ([("lottery.desc", GOOD, 'P( mood_good ) = "1.7"'),
                      ("lottery.desc", BAD, 'P( mood_bad )  = "-0.7"')], False),
    "likelihood 4e-7 over": ([("informants.desc", HAPPY, 'P( happy | mood_good ) = "0.8000004"')], True),
    "likelihood 2e-6 over": ([("informants.desc", HAPPY, 'P( happy | mood_good ) = "0.800002"')], False),
    "likelihood slightly negative": ([("informants.desc", SAYS, 'P( says_good | mood_good ) = "1.0000004"'),
                                      ("informants.desc", SAYS_NOT, 'P( says_bad | mood_good )  = "-0.0000004"')],
                                     True),
    "likelihood negative": ([("informants.desc", SAYS, 'P( says_good | mood_good ) = "1.000002"'),
                             ("informants.desc", SAYS_NOT, 'P( says_bad | mood_good )  = "-0.000002"')], False),
    "likelihood a little over 1": ([("informants.desc", SAYS, 'P( says_good | mood_good ) = "1.0000004"')], True),
    "likelihood 0.2 and 0.8 swapped": ([("informants.desc", HAPPY, 'P( happy | mood_good ) = "0.2"'),
                                        ("informants.desc", ANGRY, 'P( angry | mood_good ) = "0.8"')], True),
    "utility 1e300": (_u("1e300"), True),
    "utility 1.7e308": (_u("1.7e308"), True),
    "utility -1.7e308": (_u("-1.7e308"), True),
    "utility 1e-300": (_u("1e-300"), True),
    "utility denormal": (_u("5e-324"), True),
    "utility 0": (_u("0"), True),
    "utility 400 digits": (_u("1" * 400), False),
    "utility 1e999": (_u("1e999"), False),
    "utility overflowing": (_u("1e308*10"), False),
    "utility overflowing inside min": (_u("min(1e308*10, 1)"), False),
    "utility complex": (_u("(-1)**0.5"), False),
    "utility nan": (_u("0*(inf-inf) + 1"), False),
    "utility hidden nan": (_u("0.5 + 0*(1e200*1e200)"), False),
    "utility comparing states": (_u("1 if mood_good < mood_bad else 0"), False),
    "utility adding states": (_u("mood_good + mood_bad"), False),
    "utility a string": (_u("'high'"), False),
    "utility 2**1023": (_u("2**1023"), True),
    "utility 2**1024": (_u("2**1024"), False),
    "utility inf": (_u("inf"), False),
    "utility empty": (_u(""), False),
    "utility of another action": ([("lottery.desc", U_L1, 'U( L3 , mood_good ) = "1"')], False),
    "delta tiny": ([("lottery.desc", DELTA, 'delta = "1e-300"')], True),
    "delta huge": ([("lottery.desc", DELTA, 'delta = "1e308"')], True),
    "delta zero": ([("lottery.desc", DELTA, 'delta = "0"')], False),
    "delta negative": ([("lottery.desc", DELTA, 'delta = "-1"')], False),
    "cost tiny": ([("sensors.desc", COST, 'sensor "phone" { 1 "1e-300 * stime" }')], True),
    "cost huge": ([("sensors.desc", COST, 'sensor "phone" { 1 "1e300 * stime" }')], True),
    "cost constant": ([("sensors.desc", COST, 'sensor "phone" { 1 "2" }')], True),
    "asks a day": ([("informants.desc", ASKS, "asks { phone = 86400 }")], True),
    "asks a microsecond": ([("informants.desc", ASKS, "asks { phone = 0.000001 }")], True),
    "asks zero seconds": ([("informants.desc", ASKS, "asks { phone = 0 }")], False),
    "asks an unknown sensor": ([("informants.desc", ASKS, "asks { fone = 1 }")], False),
    "a utf-8 byte-order mark": ([("lottery.desc", "", "\ufeff")], True),
    "a byte-order mark inside": ([("lottery.desc", "%aa L1 L2", "\ufeff%aa L1 L2")], False),
    "crlf lines": ([("lottery.desc", "\n", "\r\n")], True),
    "a prior given twice": ([("lottery.desc", BAD, BAD + "\n        " + GOOD)], False),
}


def _files(tmp_path, substitutions):
    texts = dict(LOTTERY)
    for name, old, new in substitutions:
        if old == "\n":
            texts[name] = texts[name].replace(old, new)
            continue
        if old == "":  # at the start of the file
            texts[name] = new + texts[name]
            continue
        assert old in texts[name], (name, old)
        texts[name] = texts[name].replace(old, new, 1) if old.startswith("%aa") else texts[name].replace(old, new)
    paths = []
    for name, text in texts.items():
        path = tmp_path / name
        path.write_bytes(text.encode("utf-8"))
        paths.append(str(path))
    return sorted(paths)


COMMANDS = {
    "voi": ["--task", "lottery"],
    "tree": ["--task", "lottery"],
    "lookahead": ["--task", "lottery", "--request", "perfect:phone=1", "--request", "loose:phone=1"],
    "sensitivity": ["--task", "lottery"],
    "export": ["--task", "lottery", "--format", "bif"],
    "run": ["--task", "lottery"],
}


def test_there_are_fifty_borderline_sets():
    assert len(CASES) >= 50


@pytest.mark.parametrize("case", CASES)
@pytest.mark.filterwarnings("error")
def test_every_command_gives_the_verdict_check_gives(capsys, tmp_path, case):
    substitutions, accepted = CASES[case]
    paths = _files(tmp_path, substitutions)
    code, _, err = run_cli(capsys, "check", *paths)
    assert code == (0 if accepted else 2), err
    if not accepted:
        assert re.search(r"\.desc:\d+:\d+: ", err), err
    verdicts = {}
    for command, extra in COMMANDS.items():
        code, _, err = run_cli(capsys, command, *paths, *extra)
        assert "Warning" not in err, (command, err)
        verdicts[command] = (code, err.strip().splitlines()[-1:] if code else "")
    assert {c for c, _ in verdicts.values()} == {0 if accepted else 2}, verdicts
