"""The one exception type a user sees: a one-line message, turned into exit code 2 by the CLI."""


class FndgenError(Exception):
    """Bad input or a failed build step; the message names the problem (and file/line)."""
