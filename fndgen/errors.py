"""The one exception type a user sees: a one-line message, turned into exit code 2 by the CLI."""


class FndgenError(Exception):
    """Bad input or a failed build step; the message names the problem (and file/line)."""


def require_files(paths, needs: str) -> None:
    """FndgenError "<path>: not found (<needs>)" for the first of `paths` that is not a file."""
    for p in paths:
        if not p.is_file():
            raise FndgenError(f"{p}: not found ({needs})")


class ControllerStatusError(FndgenError):
    """A generated entry point returned a non-zero status; `output` holds its output (a control law's safe
    output, NaN of the other entry points)."""

    def __init__(self, message: str, status: int, output):
        super().__init__(message)
        self.status, self.output = status, output
