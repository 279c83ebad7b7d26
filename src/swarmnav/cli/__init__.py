"""The ``swarmnav`` command line: the commands (:mod:`.app`), what they print (:mod:`.console`) and
``run --jit auto``'s interpreted head start (:mod:`.tiers`)."""

from swarmnav.cli.app import app, main

__all__ = ["app", "main"]
