"""The ``fourtrack`` command line: the parser and entry point (:mod:`fourtrack.cli.app`) and
one module per family of commands."""

from fourtrack.cli.app import main

__all__ = ["main"]
