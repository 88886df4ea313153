"""Thin entry point: `python cli.py build ...` is the same as the `fndgen` console script."""

import sys

from fndgen.cli import main

if __name__ == "__main__":
    sys.exit(main())
