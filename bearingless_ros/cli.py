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


def _one_blade_note(cfg) -> None:
    """The batch analyses solve one blade; say so for a rotor of several."""
    if cfg.n_blades > 1:
        print(f"note: {cfg.path} has rotor.blades = {cfg.n_blades}; analysing one blade (the blades are "
              "identical and independent; the node and RotorRuntime run all of them)", file=sys.stderr)


def _static(args) -> int:
    from .analyses.static import solve_static
    from .configuration.build import build_system
    from .configuration.model_config import load_config
    from .mechanics.system import Inputs

    cfg = load_config(args.config)
    system, inputs, options = build_system(cfg)
    _one_blade_note(cfg)
    if args.rotor_speed is not None:
        inputs = Inputs(rotor_speed=args.rotor_speed, load_factor=inputs.load_factor)
    inputs = _steady_inputs(args, system, inputs)
    if inputs is None:
        return EXIT_BAD_INPUT
    t0 = time.perf_counter()
    sol = solve_static(system, inputs, options)
    wall = time.perf_counter() - t0
    rep = sol.report
    if not rep.converged:           # one line; no tables or JSON of a state that is not the requested one
        print(f"bearingless-rotor: static solve of {cfg.name!r} did not converge: {_not_converged(rep)}",
              file=sys.stderr)
        return EXIT_NOT_CONVERGED
    beams, clevis, hub = sol.beams, sol.clevis_loads, sol.hub_reactions
    others = {n: j for n, j in sol.joints.items()
              if next(jj for jj in system.joints if jj.name == n).role not in ("hub", "clevis")}
    print(f"model {cfg.name!r}: {system.n} unknowns, {system.n_elements} elements, "
          f"rotor speed {sol.inputs.rotor_speed:g} rad/s")
    if inputs.has_hub_motion:
        i = sol.inputs
        print(f"hub motion (hub frame): acceleration {_vec(i.hub_acceleration, 'g')} m/s^2, body rate "
              f"{_vec(i.body_rate, 'g')} rad/s, body acceleration {_vec(i.body_acceleration, 'g')} rad/s^2")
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
    for name, (angle, _, moment) in system.hinge_states(sol.x, q_ref=sol.q_ref).items():
        print(f"hinge {name}: angle {np.degrees(angle):.5g} deg, spring moment {moment:.5g} N m")
    for name, st in system.pitch_link_states(sol.x, inputs=sol.inputs, q_ref=sol.q_ref).items():
        print(f"pitch link {name}: command {np.degrees(st['pitch_command']):.4g} deg, tension {st['tension']:.5g} N "
              f"(stroke {st['stroke']:.4e} m), force on the horn {_vec(st['force'])} N")
    _print_aero(sol.aero)
    if args.json:
        out = {"model": cfg.name, "config": str(cfg.path), **sol.to_dict()}
        path = Path(args.json)
        try:
            path.write_text(json.dumps(out, indent=1, default=_jsonable))
        except OSError as exc:
            print(f"bearingless-rotor: cannot write {path}: {exc.strerror or exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        print(f"wrote {path}")
    return EXIT_OK


def _print_aero(air) -> None:
    """The built-in aerodynamics' outputs (``AeroState``), if the model has them."""
    if air is None:
        return
    print(f"aerodynamics (one blade): thrust {air.thrust:.5g} N, torque {air.torque:.5g} N m, "
          f"power {air.power / 1e3:.5g} kW; rotor: thrust {air.rotor_thrust:.5g} N, power "
          f"{air.rotor_power / 1e3:.5g} kW, C_T {air.thrust_coefficient:.4e}, C_Q {air.torque_coefficient:.4e}; "
          f"inflow v_i {air.induced_velocity:.4g} m/s (lambda {air.inflow_ratio:.4g}, mu {air.advance_ratio:.4g})")
    if air.inflow_loads is not None and np.any(air.inflow_loads):        # Pitt-Peters
        v = air.inflow_states
        print(f"Pitt-Peters inflow states: v_0 {v[0]:.4g}, v_s {v[1]:.4g}, v_c {v[2]:.4g} m/s")


def _steady_inputs(args, system, inputs):
    """``inputs`` with the pitch flags (``_pitch_inputs``) and the hub-motion
    flags of ``static``/``modes``; None (after one error line) for pitch
    flags on a model without pitch links."""
    from dataclasses import replace

    pitch = _pitch_inputs(args, system)
    if pitch is None:
        return None
    given = {k: tuple(getattr(args, k)) for k in ("hub_velocity", "hub_acceleration", "body_rate",
                                                   "body_acceleration") if getattr(args, k) is not None}
    return replace(inputs, **pitch, **given)


def _pitch_inputs(args, system) -> dict | None:
    """``--collective/--cyclic-cos/--cyclic-sin/--azimuth`` (deg) as ``Inputs``
    fields (rad); None (after one error line) when given for a model without
    pitch links."""
    vals = {"collective": args.collective, "cyclic_cos": args.cyclic_cos, "cyclic_sin": args.cyclic_sin,
            "azimuth": args.azimuth}
    if any(v for v in vals.values()) and not system.pitch_links:
        print(f"bearingless-rotor: --collective/--cyclic-cos/--cyclic-sin/--azimuth need a model with "
              f"pitch_links; {system.name!r} has none (docs/config.md)", file=sys.stderr)
        return None
    return {k: float(np.radians(v or 0.0)) for k, v in vals.items()}


def _pitch_deg(text: str) -> float:
    v = _finite_float(text)
    if abs(v) > 45.0:
        raise argparse.ArgumentTypeError(f"pitch must be within +/-45 deg, got {text}")
    return v


def _azimuth_deg(text: str) -> float:
    v = _finite_float(text)
    if abs(v) > 360.0:
        raise argparse.ArgumentTypeError(f"azimuth must be within +/-360 deg, got {text}")
    return v


def _add_pitch_arguments(parser) -> None:
    parser.add_argument("--collective", metavar="DEG", type=_pitch_deg, default=None,
                        help="collective pitch theta0 (deg) commanded through the model's pitch links")
    parser.add_argument("--cyclic-cos", metavar="DEG", type=_pitch_deg, default=None,
                        help="cyclic pitch theta1c (deg): theta = theta0 + theta1c cos psi + theta1s sin psi")
    parser.add_argument("--cyclic-sin", metavar="DEG", type=_pitch_deg, default=None,
                        help="cyclic pitch theta1s (deg)")
    parser.add_argument("--azimuth", metavar="DEG", type=_azimuth_deg, default=None,
                        help="rotor azimuth psi (deg) at which the cyclic pitch is frozen (default 0)")


def _hub_motion_flags(sp) -> None:
    """Hub (fuselage) motion flags of a steady analysis: constant inputs,
    hub-frame components (docs/theory.md (T34) - (T36))."""
    for flag, unit, what in (("--hub-velocity", "M_S", "linear velocity of the hub origin (m/s; reported, "
                              "does not load the structure)"),
                             ("--hub-acceleration", "M_S2", "inertial acceleration of the hub origin (m/s^2; "
                              "acts as gravity -a)"),
                             ("--body-rate", "RAD_S", "angular velocity of the shaft/fuselage beyond the spin "
                              "(rad/s)"),
                             ("--body-acceleration", "RAD_S2", "angular acceleration of the shaft/fuselage "
                              "(rad/s^2)")):
        sp.add_argument(flag, nargs=3, type=_finite_float, metavar=(f"X_{unit}", "Y", "Z"), default=None,
                        help=f"{what}, hub-frame components; default 0")


def _not_converged(rep) -> str:
    """What a failed static solve reached, and what to try."""
    return (f"reached load factor {rep.load_factor:.4g} of 1 after {rep.iterations} Newton iterations and "
            f"{rep.cutbacks} cut-backs ({rep.reason}; scaled residual {rep.residual_norm:.3g}); "
            "the loads or rotor speed are beyond what the model carries, or need more load steps "
            "(solver.load_steps, docs/config.md)")


def _rpm_range(text: str) -> np.ndarray:
    """``START:STOP:STEP`` (RPM, inclusive) or a comma list -> rad/s array."""
    try:
        if ":" in text:
            a, b, c = (float(v) for v in text.split(":"))
            if c <= 0 or b < a:
                raise ValueError
            rpm = np.arange(a, b + 0.5 * c, c)
        else:
            rpm = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected START:STOP:STEP or a comma list of RPM, got {text!r}") from None
    if rpm.size == 0 or not np.all(np.isfinite(rpm)) or np.any(rpm < 0) or np.any(rpm > 1e5) or rpm.size > 500:
        raise argparse.ArgumentTypeError(f"RPM values must be 0..1e5 and at most 500 of them, got {text!r}")
    return rpm * 2 * np.pi / 60.0


def _modes(args) -> int:
    from .analyses.modal import speed_sweep
    from .configuration.build import build_system
    from .configuration.model_config import load_config
    from .mechanics.system import Inputs
    from .plots.fan import fan_table, plot_fan, write_fan_csv, write_fan_json

    cfg = load_config(args.config)
    system, _, options = build_system(cfg)
    _one_blade_note(cfg)
    if args.unloaded:
        system.set_point_loads([])
    steady = _steady_inputs(args, system, Inputs())
    if steady is None:
        return EXIT_BAD_INPUT
    t0 = time.perf_counter()
    try:
        results = speed_sweep(system, args.rpm, n_modes=args.modes, options=options, inputs=steady)
    except (RuntimeError, ArithmeticError, np.linalg.LinAlgError) as exc:   # steady state or eigensolver
        print(f"bearingless-rotor: modes of {cfg.name!r} failed: {exc}", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    rows = fan_table(results)
    print(f"model {cfg.name!r}: {len(results)} speeds x {args.modes} modes in "
          f"{time.perf_counter() - t0:.2f} s (frequencies in the rotating frame)")
    print("mode 1..N: the modes in frequency order at each speed (mode 1 = lowest); each: frequency (Hz),\n"
          "label (flap, lag, tors(ion), axia(l)) and that motion's share of the mode's kinetic energy")
    header = "  rpm   " + " ".join(f"{'mode ' + str(k + 1):>19s}" for k in range(args.modes))
    print(header)
    for rpm in sorted({r["rpm"] for r in rows}):
        cells = " ".join(f"{r['frequency_hz']:9.3f} {r['kind'][:4]:4s} {r[r['kind'] + '_share']:4.0%}"
                         for r in rows if r["rpm"] == rpm)
        print(f"{rpm:7.1f} {cells}")
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        stem = out / f"{cfg.name}_modes"
        write_fan_csv(rows, f"{stem}.csv")
        write_fan_json(rows, f"{stem}.json", {"model": cfg.name, "config": str(cfg.path),
                                              "unloaded": args.unloaded})
        plot_fan(rows, f"{stem}_fan.png", title=f"{cfg.name}: fan plot")
    except OSError as exc:
        print(f"bearingless-rotor: cannot write to {out}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"wrote {stem}.csv, {stem}.json, {stem}_fan.png")
    return EXIT_OK


def _simulate(args) -> int:
    from .analyses.dynamics import IntegrationError, TimeOptions
    from .analyses.scenario import default_scenario
    from .analyses.simulation import simulate
    from .configuration.build import build_system
    from .configuration.model_config import load_config
    from .configuration.scenario import load_scenario

    cfg = load_config(args.config)
    system, _, options = build_system(cfg)
    if args.scenario:
        scenario = load_scenario(args.scenario, system)
    else:
        scenario = default_scenario(system, cfg.data["rotor"]["nominal_speed"], cfg.data["rotor"]["spin_up_time"])
    _one_blade_note(cfg)
    duration = args.duration if args.duration is not None else scenario.duration
    if duration is None:
        print("bearingless-rotor: give --duration (the scenario sets none)", file=sys.stderr)
        return EXIT_BAD_INPUT
    opts = TimeOptions(rho_inf=args.rho_inf)
    failure = ""
    try:
        hist = simulate(system, scenario, duration, args.dt, opts, options, every=args.every)
    except IntegrationError as exc:
        hist = getattr(exc, "history", None)
        if hist is None:                # the initial steady state: nothing to report or write
            print(f"bearingless-rotor: simulation of {cfg.name!r} cannot start: {exc.reason} "
                  f"(scaled residual {exc.residual:.3g}); the loads or rotor speed at t = 0 are beyond "
                  "what the model carries", file=sys.stderr)
            return EXIT_NOT_CONVERGED
        failure = (f"bearingless-rotor: the simulation diverged: {exc}; the results up to "
                   f"t = {hist.time[-1]:.6g} s are reported and written")
    print(f"model {cfg.name!r}, scenario {scenario.name!r}: {hist.steps} steps of {args.dt:g} s "
          f"to t = {hist.time[-1]:.4g} s in {hist.wall_time:.2f} s wall "
          f"(real-time factor {hist.real_time_factor:.2f}, "
          f"{np.mean(hist.iterations[1:]) if len(hist.iterations) > 1 else 0:.2f} Newton iterations/step)")
    for lay in system.layouts:
        b = lay.beam.name
        u = [hist.series(f"tip/{b}/{c}")[-1] for c in "xyz"]
        print(f"  {b:14s} tip displacement at the end {_vec(u, '.5e')} m")
    for c in system.clevises:
        for m in (*c.members, c.master):
            f = np.array([hist.series(f"{c.name}/{m.beam}/f{k}") for k in "xyz"])
            peak = np.abs(f).max(axis=1)
            print(f"  {c.name}/{m.beam:10s} peak |F| per axis {_vec(peak)} N")
    if system.has_aerodynamics:
        print(f"  aerodynamics at the end (one blade): thrust {hist.series('aero/thrust')[-1]:.5g} N, torque "
              f"{hist.series('aero/torque')[-1]:.5g} N m, power {hist.series('aero/power')[-1] / 1e3:.5g} kW, "
              f"inflow v_i {hist.series('aero/induced_velocity')[-1]:.4g} m/s")
    try:
        if args.json:
            hist.write_json(args.json)
            print(f"wrote {args.json}")
        if args.csv:
            hist.write_csv(args.csv)
            print(f"wrote {args.csv}")
    except OSError as exc:
        print(f"bearingless-rotor: cannot write output: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if failure:
        print(failure, file=sys.stderr)
        return EXIT_NOT_CONVERGED
    return EXIT_OK


def _plot_model(args) -> int:
    from .configuration.build import build_system
    from .configuration.model_config import load_config
    from .plots.model import plot_model
    cfg = load_config(args.config)
    try:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        beams = plot_model(build_system(cfg)[0], args.out, f"{cfg.data['name']} ({args.config})")
    except OSError as exc:
        print(f"bearingless-rotor: cannot write {args.out}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"wrote {args.out}: {', '.join(beams)}")
    return EXIT_OK


def _compile(args) -> int:
    from .compile.precompile import precompile

    try:
        precompile(out=lambda line: print(line, flush=True), jobs=args.jobs)
    except RuntimeError as exc:
        print(f"bearingless-rotor: {exc}", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    return EXIT_OK


def _log_recover(args) -> int:
    from .recording import RecoverError, recover

    try:
        info = recover(args.input, args.output)
    except RecoverError as exc:
        print(f"bearingless-rotor: cannot recover: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        print(f"bearingless-rotor: cannot recover {args.input}: {exc.filename or args.input}: "
              f"{exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    state = "truncated (unfinished) file" if info["truncated"] else "complete file"
    print(f"{args.input}: {state}; wrote {info['messages']} messages on {info['channels']} topics to {args.output}")
    return EXIT_OK


def _mode_count(text: str) -> int:
    """``--modes``: 1 .. 100 (as a sweep's ``modes``)."""
    v = _positive_int(text)
    if v > 100:
        raise argparse.ArgumentTypeError(f"must be 1 .. 100, got {text}")
    return v


def _positive_float(text: str) -> float:
    v = _finite_float(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return v


def _unit_interval(text: str) -> float:
    v = _finite_float(text)
    if not 0.0 <= v <= 1.0:
        raise argparse.ArgumentTypeError(f"must be in [0, 1], got {text}")
    return v


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text}")
    return v


def _workers(text: str) -> int:
    """``sweep --workers``: 1 .. the runner's bound (sweeps.runner.max_local_workers)."""
    from .sweeps.runner import workers_problem
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    why = workers_problem(v)
    if why is not None:
        raise argparse.ArgumentTypeError(why)
    return v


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
    _add_pitch_arguments(st)
    _hub_motion_flags(st)
    st.set_defaults(func=_static)
    md = sub.add_parser("modes", help="modal analysis about the steady state over a rotor-speed sweep (fan plot)",
                        description="Modes about the steady state at each rotor speed: a table, CSV, JSON and a "
                                    "fan plot (PNG).  Mode 1..N of the table are the modes in frequency order at "
                                    "each speed (mode 1 = the lowest); the fan plot draws each physical mode as "
                                    "one line, followed from speed to speed by the modal assurance criterion "
                                    "(the JSON's `branch`).  Every mode is labelled by one rule, the same in the "
                                    "table, CSV, JSON, plot and a sweep's columns: the motion that holds the "
                                    "largest share of its kinetic energy, in each beam's section frame: flap "
                                    "(along e3, out of the rotor plane for a blade), lag (along e2, in the "
                                    "plane), torsion (about the beam axis e1) or axial (along e1); the table "
                                    "shows that share, the JSON all four (<kind>_share).  A largest share near "
                                    "one half marks a coupled mode (docs/analyses.md, 'Modes and time runs').")
    md.add_argument("config", help="model YAML file")
    md.add_argument("--rpm", type=_rpm_range, default=_rpm_range("0:450:25"),
                    help="rotor speeds in RPM: START:STOP:STEP (inclusive) or a comma list (default 0:450:25)")
    md.add_argument("--modes", type=_mode_count, default=8, help="number of modes, 1 .. 100 (default 8)")
    md.add_argument("--out", default="runs", help="output folder for CSV, JSON and the fan plot PNG")
    md.add_argument("--unloaded", action="store_true",
                    help="linearise about the steady state without the model's point loads")
    _add_pitch_arguments(md)
    _hub_motion_flags(md)
    md.set_defaults(func=_modes)
    sm = sub.add_parser("simulate", help="time-domain simulation (generalized-alpha) of a scenario")
    sm.add_argument("config", help="model YAML file")
    sm.add_argument("--duration", type=_positive_float, default=None, help="simulated time (s)")
    sm.add_argument("--dt", type=_positive_float, required=True, help="time step (s)")
    sm.add_argument("--scenario", help="scenario YAML (speed schedule, load histories); "
                                       "default: spin-up to the model's nominal speed")
    sm.add_argument("--rho-inf", type=_unit_interval, default=0.8,
                    help="numerical dissipation: spectral radius at infinity, 0..1 (default 0.8)")
    sm.add_argument("--every", type=_positive_int, default=1, help="record every K-th step (default 1)")
    sm.add_argument("--json", metavar="OUT", help="write the time history as JSON")
    sm.add_argument("--csv", metavar="OUT", help="write the time history as CSV")
    sm.set_defaults(func=_simulate)
    from .flight.commands import add_commands
    add_commands(sub, _finite_float, _positive_int, _pitch_deg)       # periodic, trim
    from .validation.commands import add_command as add_validate
    add_validate(sub)
    pm = sub.add_parser("plot-model", help="figure of a model file's undeformed beams, node numbers, connections, "
                                           "frames and sign conventions (SVG or PNG)")
    pm.add_argument("config", help="model YAML file")
    pm.add_argument("-o", "--out", required=True, help="output figure (.svg or .png)")
    pm.set_defaults(func=_plot_model)
    from .ros.launcher import add_command as add_rotor
    add_rotor(sub, _positive_int, _positive_float)
    cp = sub.add_parser("compile", help="compile (or load from the cache) every numba kernel ahead of the first "
                                        "run, by running the analyses on a tiny model; make venv and the "
                                        "package install run it")
    cp.add_argument("--jobs", type=_positive_int, default=None,
                    help="processes compiling at once with a cold cache (default: the usable cores, at most 2; "
                         "1: all in this process)")
    cp.set_defaults(func=_compile)
    lg = sub.add_parser("log", help="recorded runs (MCAP)")
    lsub = lg.add_subparsers(dest="log_command", required=True, parser_class=_Parser)
    rc = lsub.add_parser("recover", help="rewrite the complete chunks of an unfinished recording (e.g. after "
                                         "SIGKILL) into a finished MCAP file")
    rc.add_argument("input", help="the unfinished .mcap")
    rc.add_argument("output", help="the finished .mcap to write")
    rc.set_defaults(func=_log_recover)

    def common(sp, runs=("run",)):
        for r in runs:
            sp.add_argument(r, help="a recording (.mcap)")
        sp.add_argument("--namespace", default=None, help="which node's topics, when the file holds several")
        sp.add_argument("--progress", action="store_true", help="show a progress bar (default: for files > 50 MB)")
        return sp
    from .logs import commands as logcmd
    li = common(lsub.add_parser("info", help="duration, topics, rates, model and min/max/RMS of key quantities"))
    li.set_defaults(func=logcmd.log_info)
    le = common(lsub.add_parser("export", help="tidy tables per quantity (docs/logs.md)"))
    le.add_argument("--csv", metavar="DIR", help="write CSV tables to DIR")
    le.add_argument("--parquet", metavar="DIR", help="write Parquet tables to DIR (needs pyarrow)")
    le.add_argument("--every", type=_positive_int, default=1, help="keep every K-th pose/wrench sample")
    le.set_defaults(func=logcmd.log_export)
    lp = common(lsub.add_parser("plot", help="PNG figures: tip, clevis loads, hub reactions, rotor speed, shapes"))
    lp.add_argument("--out", default="runs/plots", help="output folder")
    lp.add_argument("--times", help="comma list of times (s) for the deformed shapes (default: start, middle, end)")
    lp.add_argument("--every", type=_positive_int, default=1, help="keep every K-th pose/wrench sample")
    lp.set_defaults(func=logcmd.log_plot)
    lc = common(lsub.add_parser("compare", help="two runs overlaid (e.g. snubber vs no snubber)"), runs=("a", "b"))
    lc.add_argument("--out", default="runs/compare", help="output folder")
    lc.add_argument("--every", type=_positive_int, default=1, help="keep every K-th pose/wrench sample")
    lc.set_defaults(func=logcmd.log_compare)
    sw = sub.add_parser("sweep", help="design sweeps on a Dask cluster: `sweep SWEEP.yaml --out DIR` runs the cases "
                                      "(= `sweep run`), `sweep report DIR` tabulates and plots them (docs/sweeps.md)")
    ssub = sw.add_subparsers(dest="sweep_command", required=True, parser_class=_Parser)
    sr = ssub.add_parser("run", help="run the cases of a sweep file (resumable: finished cases are skipped)")
    sr.add_argument("sweep", help="sweep YAML file (docs/sweeps.md)")
    sr.add_argument("--out", required=True, help="output directory (cases.parquet, per-case results, sweep.json)")
    where = sr.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler, e.g. tcp://host:8786 "
                                                             "(default: a local cluster)")
    where.add_argument("--workers", type=_workers, default=None,
                       help="worker processes of the local cluster (single-threaded; default one per core; "
                            "at most 4 per core, and at most 256: more workers than cores only share them)")
    sr.add_argument("--quiet", action="store_true", help="no progress line")
    sr.set_defaults(func=_sweep_run)
    rp = ssub.add_parser("report", help="a table and PNG figures of the results against the varied parameters")
    rp.add_argument("dir", help="a sweep output directory")
    rp.add_argument("--out", default=None, help="report folder (default DIR/report)")
    rp.add_argument("--x", metavar="PATH", default=None,
                    help="the varied parameter on the x axis (an override path; default: each varied one)")
    rp.add_argument("--y", metavar="COLUMN", action="append", default=None,
                    help="result column(s) to plot, shell patterns allowed (e.g. 'mode_*_hz', "
                         "'clevis_blade_fz_N_*p'); repeatable; default: per analysis (docs/sweeps.md)")
    rp.set_defaults(func=_sweep_report)
    return p


def _sweep_run(args) -> int:
    from .sweeps.commands import sweep_run
    return sweep_run(args)


def _sweep_report(args) -> int:
    from .sweeps.commands import sweep_report
    return sweep_report(args)


def _sweep_argv(argv: list[str]) -> list[str]:
    """``sweep SWEEP.yaml ...`` is ``sweep run SWEEP.yaml ...``."""
    if len(argv) >= 2 and argv[0] == "sweep" and argv[1] not in ("run", "report", "-h", "--help"):
        return ["sweep", "run", *argv[1:]]
    return argv


def main(argv: list[str] | None = None) -> int:
    from .configuration.schema import ConfigError
    from .logs.reader import LogError

    argv = _sweep_argv(list(sys.argv[1:] if argv is None else argv))
    args = build_parser().parse_args(argv)
    args.argv = argv
    try:
        return args.func(args)
    except ConfigError as exc:
        print(f"bearingless-rotor: config error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except LogError as exc:
        print(f"bearingless-rotor: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("bearingless-rotor: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:            # the reader of stdout went away (`... | head`): stop quietly, as cat does
        import os
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())      # no second error when Python flushes stdout at exit
        return 141


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
