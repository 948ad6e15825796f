"""The one exception type for bad user input.

Library code raises :class:`UserError` with a single line that names what was wrong and what
would be valid; the CLI turns it into that line on stderr and exit status 2, with no traceback.
"""


class UserError(Exception):
    """Bad input from the user (a name, a path, a number, a file's contents)."""

    exit_code = 2

    def __init__(self, message: str):
        super().__init__(message.strip().replace("\n", " "))
