"""Argument handling shared by every ``bigend`` subcommand (the one low module).

Each package's command module (:mod:`simulator.cli`, :mod:`agents.rollout`,
:mod:`agents.train`, :mod:`agents.bench`, ...) builds its sub-parser with these, and
:mod:`agents.cli` composes them. This module imports nothing from the project, so
nothing imports back into it.
"""

from __future__ import annotations

import argparse
import math

__all__ = ["CLIError", "_range", "_Parser"]


class CLIError(Exception):
    """A user-facing argument error (exit code 2)."""


def _range(name, lo=None, hi=None, *, lo_open=False, integer=False, unit=""):
    """argparse type that checks a numeric range and names the argument in the error."""

    def conv(text):
        try:
            v = int(text) if integer else float(text)
        except ValueError:
            kind = "an integer" if integer else "a number"
            raise argparse.ArgumentTypeError(f"{name} must be {kind}, got {text!r}") from None
        if integer is False and not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{name}={text} is not finite")
        bad = (lo is not None and (v < lo or (lo_open and v == lo))) or (hi is not None and v > hi)
        if bad:
            left = "(" if lo_open else "["
            u = f" {unit}" if unit else ""
            raise argparse.ArgumentTypeError(
                f"{name}={text} is out of range; allowed {left}{lo}, {hi}]{u}"
            )
        return v

    conv.__name__ = name
    return conv


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one ``bigend: error: ...`` line and exit code 2."""

    def error(self, message):
        self.exit(2, f"bigend: error: {message}\n")
