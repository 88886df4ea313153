"""Long work: a plain-text progress bar on stderr, and the check that a job's memory can fit before it starts."""

from __future__ import annotations

import sys

from fndgen.errors import FndgenError


def available_memory() -> int | None:
    """Bytes of memory available now (MemAvailable of /proc/meminfo), None where unknown."""
    try:
        with open("/proc/meminfo") as f:
            return next(int(line.split()[1]) * 1024 for line in f if line.startswith("MemAvailable:"))
    except (OSError, StopIteration, ValueError):
        return None


def check_memory(size: float, what: str, fix: str) -> None:
    """Refuse work whose `size` bytes exceed half the memory available now, naming `what` and the `fix`."""
    avail = available_memory()
    if avail is not None and size > avail // 2:
        raise FndgenError(f"{what} would need {size / 2**30:.3g} GiB, more than half of the "
                          f"{avail / 2**30:.3g} GiB available; {fix}")


class Progress:
    """`\\r[#####     ]  50% label`; silent when disabled."""

    def __init__(self, label: str, enabled: bool, width: int = 30):
        self.label, self.enabled, self.width, self.last = label, enabled, width, -1

    def update(self, frac: float):
        if not self.enabled:
            return
        pct = int(100 * frac)
        if pct == self.last:
            return
        self.last = pct
        k = int(self.width * frac)
        sys.stderr.write(f"\r[{'#' * k}{' ' * (self.width - k)}] {pct:3d}% {self.label}")
        sys.stderr.flush()

    def done(self, note: str = ""):
        if self.enabled:
            if not note:
                self.update(1.0)
            sys.stderr.write(f" {note}\n" if note else "\n")
            sys.stderr.flush()
