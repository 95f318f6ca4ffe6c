"""The harness's exceptions and exit codes."""

# exit codes, the same for every verb
OK, FAILED, USAGE, BAD_INPUT = 0, 1, 2, 3


class UserError(Exception):
    """A problem with what the user gave (a file, a name, a value): a message, no traceback."""
