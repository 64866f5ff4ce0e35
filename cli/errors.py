"""The command line's error type, and how it names what the user gave on it."""

from sensorplan.descriptions.errors import DescriptionError, Given

#: The flag through which each input of the core (:class:`Given`) arrives.
FLAGS = {Given.TASK: "--task", Given.STATE: "--state", Given.REQUEST: "--request", Given.REPORT: "--report",
         Given.SEMANTICS: "--semantics"}


class BadInput(Exception):
    """Input the user can fix: a bad file, value or combination of options.

    The message is shown as it is, so it must say what is wrong and what was
    expected.
    """


def described(error: DescriptionError) -> str:
    """The error's message, with the inputs named by their flags (``--state: ...``)."""
    return error.render(FLAGS)
