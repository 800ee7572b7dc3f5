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


def _vec(v, fmt=".4e") -> str:
    return "[" + ", ".join(f"{c: {fmt}}" for c in v) + "]"


def _static(args) -> int:
    from .analyses.static import solve_static
    from .configuration.model_config import build_system, load_config
    from .mechanics.system import Inputs

    cfg = load_config(args.config)
    system, inputs, options = build_system(cfg)
    if args.rotor_speed is not None:
        inputs = Inputs(rotor_speed=args.rotor_speed, load_factor=inputs.load_factor)
    t0 = time.perf_counter()
    sol = solve_static(system, inputs, options)
    wall = time.perf_counter() - t0
    rep = sol.report
    beams, clevis, hub = sol.beams, sol.clevis_loads, sol.hub_reactions
    others = {n: j for n, j in sol.joints.items()
              if next(jj for jj in system.joints if jj.name == n).role not in ("hub", "clevis")}
    print(f"model {cfg.name!r}: {system.n} unknowns, {system.n_elements} elements, "
          f"rotor speed {sol.inputs.rotor_speed:g} rad/s")
    print(rep.summary() + f" in {wall * 1e3:.1f} ms")
    print("tip displacement (m) and rotation (rad), hub frame:")
    for name, b in beams.items():
        print(f"  {name:14s} u {_vec(b.tip_displacement, '.6e')}  rot {_vec(b.rotations[-1], '.5f')}")
    for cname, loads in clevis.items():
        print(f"{cname} loads (transmitted by each beam to the clevis, hub frame):")
        for name, ld in loads.items():
            print(f"  {name:14s} F {_vec(ld.force)} N  M {_vec(ld.moment)} N m")
    if hub:
        print("hub reactions (on each beam root, hub frame):")
        for name, ld in hub.items():
            print(f"  {name:14s} F {_vec(ld.force)} N  M {_vec(ld.moment)} N m")
    for name, j in others.items():
        print(f"  {name}: F {_vec(j.force)} N  M {_vec(j.moment)} N m (on {j.slave})")
    if args.json:
        out = {
            "model": cfg.name,
            "config": str(cfg.path),
            "converged": rep.converged,
            "iterations": rep.iterations,
            "report": dict(rep.__dict__),
            "rotor_speed": sol.inputs.rotor_speed,
            "load_factor": sol.inputs.load_factor,
            "units": {"length": "m", "angle": "rad", "force": "N", "moment": "N m"},
            "beams": {name: {**b.to_dict(), "converged": rep.converged, "iterations": rep.iterations}
                      for name, b in beams.items()},
            "clevis": {c: {b: ld.to_dict() for b, ld in loads.items()} for c, loads in clevis.items()},
            "hub": {b: ld.to_dict() for b, ld in hub.items()},
            "joints": {name: j.to_dict() for name, j in sol.joints.items()},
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


def _finite_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not np.isfinite(v) or abs(v) > 1e4:
        raise argparse.ArgumentTypeError(f"must be finite and |value| <= 1e4, got {text}")
    return v


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="bearingless-rotor",
                description="Geometrically exact multibody analysis of a bearingless rotor blade.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    st = sub.add_parser("static", help="nonlinear static (or steady rotating) solve of a model file")
    st.add_argument("config", help="model YAML file (see docs/config.md)")
    st.add_argument("--json", metavar="OUT", help="write per-beam result arrays to this JSON file")
    st.add_argument("--rotor-speed", metavar="RAD_S", type=_finite_float, default=None,
                    help="rotor speed (rad/s) of a steady rotating solve; default: the model's rotor.rotor_speed")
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
