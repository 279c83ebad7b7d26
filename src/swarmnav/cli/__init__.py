"""The ``swarmnav`` command line: the commands (:mod:`.app`), what they print (:mod:`.console`) and
``run --jit auto``'s interpreted head start (:mod:`.tiers`)."""

from __future__ import annotations

import sys
from typing import Any


def main() -> None:
    """The console script. ``--version`` alone answers before the commands (typer, rich, numba) are
    imported, in a tenth of the time."""
    if sys.argv[1:] == ["--version"]:
        from swarmnav import __version__

        print(f"swarmnav {__version__}")
        return
    from swarmnav.cli.app import main as run_app

    run_app()


def __getattr__(name: str) -> Any:
    if name == "app":
        from swarmnav.cli.app import app

        return app
    raise AttributeError(f"module 'swarmnav.cli' has no attribute {name!r}")


__all__ = ["app", "main"]
