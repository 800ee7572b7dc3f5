"""The ``validate`` command: run the validation cases and print their Markdown table
(docs/validation.md), or write the whole page.

Exit codes as every command: 0 every case within its tolerance, 1 a case outside it; the summary
is one line on stderr.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

__all__ = ["add_command"]

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def add_command(sub) -> None:
    """The subcommand on the CLI's subparsers (``cli.build_parser``)."""
    va = sub.add_parser("validate", help="run the validation cases (stated references and tolerances) and print "
                                         "their Markdown table (docs/validation.md)")
    va.add_argument("--fast", action="store_true", help="leave out the time and periodic cases")
    va.add_argument("--write", metavar="PAGE", help="write the whole page (docs/validation.md) instead of printing "
                                                    "the table")
    va.set_defaults(func=_validate)


def _validate(args) -> int:
    from .table import run_cases, validation_page, validation_table
    t0 = time.perf_counter()
    results = run_cases(fast=args.fast)
    failed = [r.case.key for r in results if not r.passed]
    if args.write:
        try:
            Path(args.write).parent.mkdir(parents=True, exist_ok=True)
            Path(args.write).write_text(validation_page(results))
        except OSError as exc:
            print(f"validate: cannot write {args.write}: {exc.strerror or exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
    else:
        sys.stdout.write(validation_table(results))
    verdict = f"outside tolerance: {', '.join(failed)}" if failed else "all within tolerance"
    print(f"validate: {len(results)} cases, {verdict}, {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return EXIT_FAILED if failed else EXIT_OK
