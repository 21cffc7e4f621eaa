"""The optional parts of robocue and the commands that need them.

``pip install robocue`` is enough for the main job (``robocue run`` with the washouts); the rest
come as extras: ``mpc`` (the joint-space MPC's QP solver, DAQP), ``solvers`` (the other QP
solvers the MPC benchmarks compare), ``live`` (a joystick or the keyboard, pygame),
``evaluate`` (batch work on a Dask cluster), ``view`` (the 3-D view, viser), ``docs`` (the
documentation site) and ``all``. A command whose extra is missing says which on one line and
exits 2, before it starts anything.
"""

from __future__ import annotations

import argparse
import importlib.util

from pipeline.chain.algorithms import MPC, parse_label
from pipeline.errors import PipelineError

EXTRAS = {"mpc": "daqp", "solvers": "osqp", "live": "pygame", "evaluate": "distributed",
          "view": "viser", "docs": "mkdocs"}
"""Each extra and the module that says it is installed."""


class MissingExtra(PipelineError):
    """A command needs an extra that is not installed."""


def installed(extra: str) -> bool:
    """Whether the module of ``extra`` can be imported (found, without importing it)."""
    try:
        return importlib.util.find_spec(EXTRAS[extra]) is not None
    except (ImportError, ValueError):  # ValueError: a module set to None (blocked)
        return False


def needed(args: argparse.Namespace) -> list[tuple[str, str]]:
    """(extra, what needs it) for the command line ``args``."""
    needs = []
    labels = [getattr(args, "algo", None), *(getattr(args, "algos", None) or [])]
    if any(_algorithm(label) == MPC for label in labels if label):
        needs.append(("mpc", "the MPC (--algo mpc)"))
    elif getattr(args, "compare", False):
        needs.append(("mpc", "run --compare (it compares the MPC too)"))
    if args.command == "view" or getattr(args, "view", False):
        needs.append(("view", "the 3-D view"))
    if getattr(args, "controls", "zenoh") in ("joystick", "keyboard"):
        needs.append(("live", f"--controls {args.controls}"))
    if args.command in ("evaluate", "tune") and not getattr(args, "sequential", True):
        needs.append(("evaluate", "a Dask cluster (--sequential runs without one)"))
    return needs


def _algorithm(label: str) -> str | None:
    try:
        return parse_label(label)[0]
    except ValueError:  # not a label: the command refuses it itself
        return None


def check(args: argparse.Namespace) -> None:
    """Raises :class:`MissingExtra` for the first extra ``args`` need that is missing."""
    for extra, why in needed(args):
        if not installed(extra):
            raise MissingExtra(f"robocue {args.command}: {why} needs the '{extra}' extra "
                               f"({EXTRAS[extra]}): pip install 'robocue[{extra}]'")
