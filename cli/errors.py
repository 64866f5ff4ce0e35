"""The command line's error type, and how it names what the user gave on it."""

import unicodedata

from sensorplan.descriptions.errors import DescriptionError, Given

#: The flag through which each input of the core (:class:`Given`) arrives.
FLAGS = {Given.TASK: "--task", Given.STATE: "--state", Given.REQUEST: "--request", Given.REPORT: "--report",
         Given.SEMANTICS: "--semantics", Given.EVIDENCE: "--evidence", Given.LIKELIHOOD: "--likelihood"}


class BadInput(Exception):
    """Input the user can fix: a bad file, value or combination of options.

    The message is shown as it is, so it must say what is wrong and what was
    expected.
    """


def described(error: DescriptionError, command: str) -> str:
    """The error's message, with the inputs named by their flags, each said as a usage error of ``command``
    is (``sensorplan voi: --state: ...``); a problem in a file stays ``FILE:LINE:COL: ...``."""
    return error.render(FLAGS, f"sensorplan {command}")


def printable(text: str) -> str:
    r"""``text`` with every control or format character but newline and tab escaped, so that a message
    quoting what a user gave (a flag's value, a file's name) cannot drive the terminal.

    >>> printable("no task named '\x1b[31mred\x07'; tasks: a\u202eb")
    "no task named '\\x1b[31mred\\x07'; tasks: a\\u202eb"
    """
    if text.isprintable():
        return text
    return "".join(c if c in "\n\t" or unicodedata.category(c)[0] != "C" else
                   (f"\\x{ord(c):02x}" if ord(c) < 0x100 else f"\\u{ord(c):04x}" if ord(c) < 0x10000
                    else f"\\U{ord(c):08x}") for c in text)
