"""The one error type the command line turns into exit status 2."""


class BadInput(Exception):
    """Input the user can fix: a bad file, value or combination of options.

    The message is shown as it is, so it must say what is wrong and what was
    expected.
    """
