"""The ``bearingless-rotor`` command line (also ``python -m bearingless_ros``).

Exit codes: 0 success, 1 the analysis did not converge, 2 bad input
(configuration, arguments, unreadable files) — with a one-line message and
no traceback.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

__all__ = ["main"]

EXIT_OK, EXIT_NOT_CONVERGED, EXIT_BAD_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse exits 2 too; keep it one line
        self.print_usage(sys.stderr)
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def _static(args) -> int:
    from .analyses.static import solve_static
    from .configuration.model_config import build_system, load_config

    cfg = load_config(args.config)
    system, inputs, options = build_system(cfg)
    t0 = time.perf_counter()
    sol = solve_static(system, inputs, options)
    wall = time.perf_counter() - t0
    rep = sol.report
    beams = sol.beams
    joints = sol.joints
    print(f"model {cfg.name!r}: {system.n} unknowns, {system.n_elements} elements, "
          f"rotor speed {sol.inputs.rotor_speed:g} rad/s")
    print(rep.summary() + f" in {wall * 1e3:.1f} ms")
    for name, b in beams.items():
        u = b.tip_displacement
        print(f"  {name}: tip displacement [{u[0]: .6e}, {u[1]: .6e}, {u[2]: .6e}] m, "
              f"tip rotation [{b.rotations[-1][0]: .5f}, {b.rotations[-1][1]: .5f}, "
              f"{b.rotations[-1][2]: .5f}] rad")
    for name, j in joints.items():
        print(f"  {name}: force [{j.force[0]: .4e}, {j.force[1]: .4e}, {j.force[2]: .4e}] N, "
              f"moment [{j.moment[0]: .4e}, {j.moment[1]: .4e}, {j.moment[2]: .4e}] N m")
    if args.json:
        out = {
            "model": cfg.name,
            "config": str(cfg.path),
            "converged": rep.converged,
            "iterations": rep.iterations,
            "report": {k: v for k, v in rep.__dict__.items()},
            "rotor_speed": sol.inputs.rotor_speed,
            "load_factor": sol.inputs.load_factor,
            "units": {"length": "m", "angle": "rad", "force": "N", "moment": "N m"},
            "beams": {name: {**b.to_dict(), "converged": rep.converged, "iterations": rep.iterations}
                      for name, b in beams.items()},
            "joints": {name: j.to_dict() for name, j in joints.items()},
        }
        path = Path(args.json)
        try:
            path.write_text(json.dumps(out, indent=1, default=_jsonable))
        except OSError as exc:
            print(f"bearingless-rotor: cannot write {path}: {exc.strerror or exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        print(f"wrote {path}")
    return EXIT_OK if rep.converged else EXIT_NOT_CONVERGED


def _jsonable(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    raise TypeError(f"not JSON serialisable: {type(v).__name__}")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="bearingless-rotor",
                description="Geometrically exact multibody analysis of a bearingless rotor blade.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    st = sub.add_parser("static", help="nonlinear static (or steady rotating) solve of a model file")
    st.add_argument("config", help="model YAML file (see docs/config.md)")
    st.add_argument("--json", metavar="OUT", help="write per-beam result arrays to this JSON file")
    st.set_defaults(func=_static)
    return p


def main(argv: list[str] | None = None) -> int:
    from .configuration.schema import ConfigError

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ConfigError as exc:
        print(f"bearingless-rotor: config error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("bearingless-rotor: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
