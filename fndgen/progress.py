"""Plain-text progress bar on stderr."""

from __future__ import annotations

import sys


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
