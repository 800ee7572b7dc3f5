"""The command-line reference, docs/cli.md, generated from the parser the
command runs (``cli.build_parser``): every command and subcommand with its
usage, arguments and help, as ``--help`` prints them at 100 columns."""
from __future__ import annotations

import argparse
import os

from . import cli

__all__ = ["cli_reference"]

WIDTH = 100            # columns of the help text on the page (argparse reads COLUMNS)


def _commands(parser: argparse.ArgumentParser, prefix: str = ""):
    """(name, parser) of ``parser``'s subcommands, depth first (``log info``, ``sweep run``, ...)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield prefix + name, sub
                yield from _commands(sub, prefix + name + " ")


def cli_reference() -> str:
    """The page docs/cli.md (Markdown)."""
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(WIDTH)
    try:
        parser = cli.build_parser()
        out = ["# Command-line reference", "",
               "<!-- generated from bearingless_ros/cli.py: .venv/bin/python tools/gen_config_docs.py -->", "",
               "`bearingless-rotor` (in the project venv: `.venv/bin/bearingless-rotor`, or",
               "`.venv/bin/python -m bearingless_ros`) and its commands, as `--help` prints them.  Exit status:",
               "0 done, 2 bad input (one line on stderr), others as each command says.", "",
               "```text", parser.format_help().rstrip(), "```", ""]
        for name, sub in _commands(parser):
            out += [f"## `{name}`", "", "```text", sub.format_help().rstrip(), "```", ""]
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old
    return "\n".join(out)
