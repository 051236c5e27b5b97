"""The report's two kinds of expected failure."""


class BadInput(Exception):
    """The study file or the test data cannot be used: a one-line message, exit code 2."""


class Skip(Exception):
    """A figure cannot be made for this study: the reason goes into the report in its place."""
