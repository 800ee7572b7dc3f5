"""A rotor of N identical blades (issue 9, part 4): the model field, the
runtime (blades at psi_k = 2 pi k / N in one hub frame, per-blade loads,
lock-step), and logs of N-bladed recordings.

References: the rotation Rz(psi) is computed here with numpy, independently
of the package; blade-frame solutions of identical blades under identical
blade-frame loads are identical, so blade k's hub-frame results must equal
blade 0's turned by psi_k (tolerance 1e-9 relative to each quantity's
magnitude: the rotation's rounding, ~1e-16, plus nothing else).
"""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
import yaml

from bearingless_ros.analyses.dynamics import Integrator
from bearingless_ros.rotor.arrangement import blade_prefix, split_blade
from bearingless_ros.configuration.model_config import ConfigError, build_system, load_config
from bearingless_ros.mechanics.system import Inputs
from bearingless_ros.rotor import InputError, RotorRuntime, SpeedRamp

from testkit import ROOT

SMALL = ROOT / "test" / "data" / "small_rotor.yaml"
DT = 1e-3
TOL = 1e-9


def _rotor_file(tmp_path, blades, name="rotor.yaml"):
    p = tmp_path / name
    p.write_text(f"extends: {SMALL}\nname: small_rotor_{blades}\nrotor:\n  blades: {blades}\n")
    return p


def _rotor(tmp_path, blades, **kw):
    cfg = load_config(_rotor_file(tmp_path, blades))
    return RotorRuntime.from_config(cfg, DT, initial_speed=20.0, **kw)


def Rz(psi):
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def quat_matrix(q):
    """Rotation matrices (..., 3, 3) of unit quaternions (w, x, y, z)."""
    w, x, y, z = np.moveaxis(np.asarray(q), -1, 0)
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                     np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                     np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def close(a, b, what):
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = max(np.abs(b).max(initial=0.0), 1e-30)
    err = np.abs(a - b).max(initial=0.0) / scale
    assert err <= TOL, f"{what}: relative error {err:.3e}"


def assert_rotated(snap_k, snap_0, psi):
    """Every hub-frame quantity of blade k is blade 0's turned by Rz(psi);
    section- and connection-frame quantities are equal."""
    R = Rz(psi)
    assert snap_k.beams.keys() == snap_0.beams.keys()
    for name, b0 in snap_0.beams.items():
        bk = snap_k.beams[name]
        for f in ("points", "displacements", "rotations", "forces_hub", "moments_hub"):
            close(getattr(bk, f), getattr(b0, f) @ R.T, f"{name}.{f}")
        for f in ("forces", "moments", "s", "s_elements"):
            close(getattr(bk, f), getattr(b0, f), f"{name}.{f}")
        close(quat_matrix(bk.orientations), R @ quat_matrix(b0.orientations), f"{name}.orientations")
        assert np.allclose(np.linalg.norm(bk.orientations, axis=1), 1.0, atol=1e-12)
    pairs = [(snap_k.hub[b], snap_0.hub[b], f"hub/{b}") for b in snap_0.hub]
    pairs += [(snap_k.clevis[c][b], snap_0.clevis[c][b], f"clevis/{b}") for c in snap_0.clevis for b in snap_0.clevis[c]]
    assert pairs
    for ck, c0, what in pairs:
        for f in ("position", "force", "moment"):
            close(getattr(ck, f), R @ getattr(c0, f), f"{what}.{f}")
        for f in ("force_local", "moment_local"):
            close(getattr(ck, f), getattr(c0, f), f"{what}.{f}")


# ---------------------------------------------------------------------- model file
@pytest.mark.parametrize("value, message", [
    (0, "must be >= 1, <= 16, got 0"), (-2, "must be >= 1, <= 16, got -2"), (17, "must be >= 1, <= 16, got 17"),
    (2.5, "must be an integer, got 2.5"), ("four", "must be an integer, got 'four'"),
    (True, "must be an integer, got True"), (None, "must be an integer, got None")])
def test_bad_blade_counts_are_config_errors(tmp_path, value, message):
    p = tmp_path / "m.yaml"
    p.write_text(yaml.safe_dump({"extends": str(SMALL), "rotor": {"blades": value}}))
    with pytest.raises(ConfigError) as exc:
        load_config(p)
    assert str(exc.value) == f"{p}: rotor.blades: {message}"
    proc = subprocess.run([sys.executable, "-m", "bearingless_ros", "static", str(p)], capture_output=True,
                          text=True, cwd=ROOT)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and "rotor.blades" in proc.stderr


def test_blade_count_default_and_shipped_rotor():
    assert load_config(SMALL).n_blades == 1
    rotor = load_config(ROOT / "config" / "bo105_rotor.yaml")
    blade = load_config(ROOT / "config" / "bo105_bmr.yaml")
    assert rotor.n_blades == 4 and rotor.name == "bo105_rotor"
    # everything but the blade count (and name/description) comes from bo105_bmr.yaml
    for key in ("beams", "clevis", "joints", "snubbers", "solver"):
        assert rotor.data[key] == blade.data[key], key
    assert {**rotor.data["rotor"], "blades": 1} == blade.data["rotor"]
    assert load_config(ROOT / "config" / "bo105_rotor.yaml").data["rotor"]["nominal_speed"] == 44.506


def test_blade_naming_rule():
    assert blade_prefix(0, 1) == ""
    assert [blade_prefix(k, 4) for k in range(4)] == ["blade_0/", "blade_1/", "blade_2/", "blade_3/"]
    assert split_blade("blade_2/clevis/flexbeam_1/wrench") == (2, "clevis/flexbeam_1/wrench")
    assert split_blade("/blade_10/load") == (10, "load")
    assert split_blade("blade") == (None, "blade") and split_blade("blade_01/x") == (None, "blade_01/x")
    for k, n in ((1, 1), (4, 4), (-1, 3)):
        with pytest.raises(ValueError):
            blade_prefix(k, n)


# ---------------------------------------------------------------------- runtime
def test_single_blade_is_unchanged(tmp_path):
    """N = 1 (the model's default) is today's runtime: its states are those
    of a bare Integrator stepped one step at a time with the same inputs
    (bit for bit), results unrotated."""
    system, _, so = build_system(load_config(SMALL))
    rt = RotorRuntime(system, DT, initial_speed=20.0, static_options=so)
    assert rt.n_blades == 1 and rt.workers == 1 and rt.blade_prefix(0) == "" and rt.integrator is rt.blades[0].integrator
    ref_sys, _, _ = build_system(load_config(SMALL))
    ref = Integrator.from_steady(ref_sys, Inputs(rotor_speed=20.0), list(ref_sys.point_loads), static_options=so)
    ref.warm_up(DT)
    rt.command_rotor_speed(25.0)
    ramp = SpeedRamp(20.0, 25.0, 0.0, 0.5 * math.pi * 5.0 / 20.0)
    rt.set_load("blade/tip", (0.0, 3.0, 5.0), (1.0, 0.0, 0.0))
    loads = rt.loads
    assert rt.advance(0.03) == 30
    for _ in range(30):
        ref.step(DT, Inputs(rotor_speed=ramp(ref.t + DT)), loads)
    # one compiled run of 30 steps in the runtime: t = 30 dt in one sum, the loop's t by 30 additions
    assert np.array_equal(rt.integrator.x, ref.x) and rt.time == pytest.approx(ref.t, rel=1e-14)
    snap = rt.snapshot()
    assert snap.blade == 0 and snap.azimuth == 0.0
    assert np.array_equal(snap.beams["blade"].points, ref_sys.layout("blade").beam.mesh.x_points
                          + ref_sys.point_states(ref.x, ref.q_ref)["blade"][0])
    # a file without `blades` and one with `blades: 1` build the same runtime
    one = _rotor(tmp_path, 1)
    assert one.n_blades == 1 and one.workers == 1


def test_blade_k_is_blade_0_turned_by_its_azimuth(tmp_path):
    """Three blades (psi = 0, 120, 240 deg) under the same blade-frame loads
    (the model's dead z tip force, the same follower load, a speed ramp):
    blade k's state equals blade 0's in its own frame bit for bit, and its
    hub-frame snapshot is blade 0's turned by Rz(psi_k)."""
    rt = _rotor(tmp_path, 3)
    assert rt.n_blades == 3 and rt.workers == 2
    assert [b.azimuth for b in rt.blades] == pytest.approx([0.0, 2 * np.pi / 3, 4 * np.pi / 3], abs=0)
    rt.command_rotor_speed(24.0)
    for k in range(3):
        rt.set_load("blade/node_4", (2.0, -1.0, 8.0), (0.5, 0.2, 0.0), blade=k)     # follower
    assert rt.advance(0.04) == 40
    x0 = rt.blades[0].integrator.x
    s0 = rt.snapshot(0)
    for k in (1, 2):
        assert np.array_equal(rt.blades[k].integrator.x, x0)
        sk = rt.snapshot(k)
        assert sk.time == s0.time and sk.blade == k and sk.azimuth == rt.blades[k].azimuth
        assert_rotated(sk, s0, 2 * np.pi * k / 3)
    # four blades: quarter turns (cos 90 deg is not exactly 0: still a rotation to check)
    rt4 = _rotor(tmp_path, 4)
    rt4.advance(0.01)
    for k in range(1, 4):
        assert_rotated(rt4.snapshot(k), rt4.snapshot(0), np.pi * k / 2)
    rt.close()
    rt4.close()


def test_a_load_on_blade_k_reaches_only_blade_k(tmp_path):
    rt = _rotor(tmp_path, 4)
    rt.set_load("blade/tip", (0.0, 0.0, 40.0), (0.0, 0.0, 0.0), blade=2)
    rt.set_load("flexbeam_1/node_2/hub_aligned", (5.0, 0.0, 0.0), (0.0, 0.0, 0.0), blade=2)
    assert rt.advance(0.02) == 20
    def plain(loads):
        return [(ld.beam, ld.point, ld.follower, *ld.force, *ld.moment) for ld in loads]
    for k in (0, 1, 3):
        assert plain(rt.blades[k].loads) == plain(rt.blades[0].loads)
        assert np.array_equal(rt.blades[k].integrator.x, rt.blades[0].integrator.x)
    model_loads = {(ld.beam, ld.point, ld.follower) for ld in rt.blades[0].loads}
    assert {(ld.beam, ld.point, ld.follower) for ld in rt.blades[2].loads} == model_loads | {
        ("blade", 6, True), ("flexbeam_1", 2, False)}
    assert not np.allclose(rt.blades[2].integrator.x, rt.blades[0].integrator.x, rtol=1e-6, atol=0)
    # the tip of blade 2 moves up against blade 0's by about the follower load's static deflection
    dz = rt.snapshot(2).beams["blade"].displacements[-1, 2] - rt.snapshot(0).beams["blade"].displacements[-1, 2]
    assert dz > 1e-4
    for bad in (4, -1, 1.0, True, "1"):
        with pytest.raises(InputError, match="blade .* does not exist; the rotor has blades 0..3"):
            rt.set_load("blade/tip", (0, 0, 1.0), (0, 0, 0), blade=bad)
    with pytest.raises(InputError, match="does not exist"):
        rt.snapshot(4)
    assert rt.status.rejected_inputs == 5
    rt.close()


def test_hub_aligned_load_on_blade_k_is_turned_into_its_frame(tmp_path):
    """A dead (hub_aligned) load F in rotor_hub components on blade k acts
    like the load Rz(-psi_k) F on a lone blade (blade 0 of a one-bladed
    rotor) whose results are then turned by psi_k; follower loads are not
    turned.  Reference: Rz from numpy."""
    psi = 2 * np.pi / 3
    F, M = np.array([30.0, -20.0, 50.0]), np.array([4.0, 6.0, -2.0])
    Ff, Mf = np.array([0.0, 10.0, 5.0]), np.array([1.0, 0.0, 0.0])
    rotor = _rotor(tmp_path, 3)
    lone = _rotor(tmp_path, 1)
    rotor.set_load("blade/tip/hub_aligned", F, M, blade=1)
    rotor.set_load("torque_tube/node_1", Ff, Mf, blade=1)
    lone.set_load("blade/tip/hub_aligned", Rz(psi).T @ F, Rz(psi).T @ M)
    lone.set_load("torque_tube/node_1", Ff, Mf)
    rotor.advance(0.03)
    lone.advance(0.03)
    close(rotor.blades[1].integrator.x, lone.integrator.x, "state of blade 1 against the lone blade")
    assert_rotated(rotor.snapshot(1), lone.snapshot(0), psi)
    dead = [ld for ld in rotor.blades[1].input_loads.values() if ld.beam == "blade" and not ld.follower and ld.point == 6]
    assert len(dead) == 1
    close(dead[0].force, Rz(-psi) @ F, "blade-frame force")
    close(dead[0].moment, Rz(-psi) @ M, "blade-frame moment")
    fol = [ld for ld in rotor.blades[1].input_loads.values() if ld.beam == "torque_tube"]
    assert np.array_equal(fol[0].force, Ff) and np.array_equal(fol[0].moment, Mf)
    rotor.close()


def test_parallel_and_sequential_stepping_agree(tmp_path):
    """The thread pool changes nothing: 2 workers and 1 give the same
    states bit for bit, and blade 0 of a rotor equals a lone blade."""
    runs = []
    for workers in (2, 1):
        rt = _rotor(tmp_path, 4, workers=workers)
        assert rt.workers == workers
        rt.command_rotor_speed(22.0)
        rt.set_load("blade/tip/hub_aligned", (10.0, 0.0, 20.0), (0, 0, 0), blade=3)
        rt.advance(0.025)
        runs.append([b.integrator.x.copy() for b in rt.blades])
        rt.close()
    for a, b in zip(*runs):
        assert np.array_equal(a, b)
    lone = _rotor(tmp_path, 1)
    lone.command_rotor_speed(22.0)
    lone.advance(0.025)
    assert np.array_equal(runs[0][0], lone.integrator.x)


def test_a_failing_blade_rejects_its_load_and_the_rotor_goes_on(tmp_path):
    """A load blade 2 cannot follow: every blade goes back to the start of
    the batch (lock-step), blade 2's load is rejected (its load before is
    back in effect), the other blades' new loads stand, and the whole rotor
    takes the batch again: all reach the same time.  The rotor reports
    ERROR naming blade 2 and the rejected target.  Reference: a rotor that
    never got blade 2's load (equal within the Newton tolerance, 1e-9 m)."""
    from bearingless_ros.analyses.dynamics import TimeOptions
    opts = TimeOptions(max_iterations=4, max_cutbacks=2)
    rt = _rotor(tmp_path, 4, max_force=1e12, options=opts)
    ref = _rotor(tmp_path, 4, max_force=1e12, options=opts)
    rt.advance(0.01)
    ref.advance(0.01)
    for r in (rt, ref):
        r.set_load("blade/tip", (0, 0, 5.0), (0, 0, 0), blade=1)
    rt.set_load("blade/tip/hub_aligned", (0, 0, 1e10), (0, 0, 0), blade=2)
    assert rt.advance(0.02) == 10 and ref.advance(0.02) == 10
    st = rt.status
    assert st.level == "ERROR" and "blade_2/blade/tip/hub_aligned rejected" in st.message, st.message
    assert st.message.startswith("solver diverged on blade_2") and st.failures == 1
    assert st.rejected_by_reason == {"diverged": 1} and not rt.stalled
    assert all(b.integrator.t == pytest.approx(0.02, abs=1e-12) for b in rt.blades)
    assert [list(ld.force) for ld in rt.blades[2].loads] == [[0.0, 0.0, 20.0]]
    assert [list(ld.force) for ld in rt.blades[1].loads] == [[0.0, 0.0, 20.0], [0.0, 0.0, 5.0]]
    for k in range(4):
        a, b = rt.snapshot(k).beams["blade"].points, ref.snapshot(k).beams["blade"].points
        assert np.abs(a - b).max() < 1e-9, k
    assert rt.advance(0.03) == 10 and rt.status.level == "OK"
    rt.close()
    ref.close()


def test_rotor_status_aggregates_the_blades(tmp_path):
    rt = _rotor(tmp_path, 2, max_force=100.0)
    with pytest.raises(InputError):
        rt.set_load("blade/tip", (0, 0, 1e3), (0, 0, 0), blade=1)
    with pytest.raises(InputError):
        rt.command_rotor_speed(-1.0)
    rt.set_load("blade/tip", (0, 0, 1.0), (0, 0, 0), blade=0)
    rt.set_load("blade/tip", (0, 0, 2.0), (0, 0, 0), blade=0)
    rt.advance(0.005)
    st = rt.status
    assert st.rejected_inputs == 2 and st.superseded_inputs == 1 and st.steps == 5 and st.level == "OK"
    assert rt.blades[1].status.rejected_inputs == 1 and rt.blades[0].status.superseded_inputs == 1
    rt.close()


def test_blades_must_be_separate_instances_of_one_model():
    system, _, so = build_system(load_config(SMALL))
    with pytest.raises(ValueError, match="shares its StructuralSystem"):
        RotorRuntime([system, system], DT, static_options=so)
    other, _, _ = build_system(load_config(ROOT / "config" / "table1_cantilever.yaml"))
    with pytest.raises(ValueError, match="differs from blade 0"):
        RotorRuntime([system, other], DT, static_options=so)


# ---------------------------------------------------------------------- logs
def _record(tmp_path, blades, steps=20, every=2):
    """A recording as the node writes it (recorder + message conversion,
    topic names from arrangement.blade_prefix), without a node."""
    pytest.importorskip("rclpy", reason="message conversion needs the ROS 2 Python wheels (make test)")
    from std_msgs.msg import Float64

    from bearingless_ros.configuration.model_config import read_yaml
    from bearingless_ros.recording import McapRecorder
    from bearingless_ros.ros import messages as conv

    cfg_path = _rotor_file(tmp_path, blades)
    rt = RotorRuntime.from_config(load_config(cfg_path), DT, initial_speed=20.0)
    system = rt.system
    clevis = [m for c in system.clevises for m in (*c.members, c.master)]
    hub = [j.slave for j in system.joints if j.role == "hub"]
    rec_path = tmp_path / f"rotor{blades}.mcap"
    epoch = 1_700_000_000.0
    snaps = []
    load_t = {}
    with McapRecorder(rec_path, metadata={"model": f"small_rotor_{blades}",
                                          "model_yaml": yaml.safe_dump(read_yaml(cfg_path), sort_keys=False)}) as rec:
        def topic(name, typ):
            rec.topic("/" + name, typ)
        for k in range(blades):
            pre = rt.blade_prefix(k)
            for b in system.beams:
                topic(f"{pre}beams/{b.name}/poses", "geometry_msgs/msg/PoseArray")
            for ref in clevis:
                topic(f"{pre}clevis/{ref.beam}/wrench", "geometry_msgs/msg/WrenchStamped")
            for ref in hub:
                topic(f"{pre}hub/{ref.beam}/wrench", "geometry_msgs/msg/WrenchStamped")
            topic(f"{pre}load", "geometry_msgs/msg/WrenchStamped")
        topic("hub/rotor_speed", "std_msgs/msg/Float64")
        for i in range(steps // every + 1):
            if i:
                rt.advance(rt.time + every * DT)
            t = epoch + rt.time
            ns = int(round(t * 1e9))
            per_blade = []
            for k in range(blades):
                pre = rt.blade_prefix(k)
                s = rt.snapshot(k)
                per_blade.append(s)
                for name, b in s.beams.items():
                    rec.write(f"/{pre}beams/{name}/poses", conv.pose_array(b, t), ns)
                for ref in clevis:
                    ld = s.clevis["clevis"][ref.beam]
                    rec.write(f"/{pre}clevis/{ref.beam}/wrench", conv.wrench(ld.force, ld.moment, t, "x"), ns)
                for ref in hub:
                    ld = s.hub[ref.beam]
                    rec.write(f"/{pre}hub/{ref.beam}/wrench", conv.wrench(ld.force, ld.moment, t, "x"), ns)
            rec.write("/hub/rotor_speed", Float64(data=float(rt.rotor_speed)), ns)
            snaps.append(per_blade)
            if i == 3:                          # one load input per blade, as the node records them
                for k in range(blades):
                    w = conv.wrench((0.0, 0.0, 10.0 + k), (0.0, 0.0, 0.0), t, "blade/tip/hub_aligned")
                    rec.write(f"/{rt.blade_prefix(k)}load", w, ns)
                    rt.set_load("blade/tip/hub_aligned", (0.0, 0.0, 10.0 + k), (0, 0, 0), blade=k)
                    load_t[k] = t - epoch
    rt.close()
    return rec_path, snaps, rt


@pytest.fixture(scope="module")
def four(tmp_path_factory):
    return _record(tmp_path_factory.mktemp("four"), 4)


def test_log_of_four_blades_reads_every_blade(four):
    from bearingless_ros.logs import RunLog
    rec, snaps, rt = four
    with RunLog(rec) as log:
        assert log.n_blades == 4 and log.namespace == ""
        d = log.load()
    assert d.n_blades == 4 and d.blades == pytest.approx({k: np.pi * k / 2 for k in range(4)})
    beams = [b.name for b in rt.system.beams]
    assert sorted(d.nodes) == sorted(f"blade_{k}/{b}" for k in range(4) for b in beams)
    assert sorted(d.clevis) == sorted(f"blade_{k}/{b}" for k in range(4) for b in
                                      ("flexbeam_1", "flexbeam_2", "torque_tube", "blade"))
    assert sorted(d.hub) == sorted(f"blade_{k}/{b}" for k in range(4) for b in ("flexbeam_1", "flexbeam_2"))
    for k in range(4):
        key = f"blade_{k}/blade"
        assert len(d.nodes[key]) == len(snaps)
        for i, per_blade in enumerate(snaps):        # what was written, bit for bit
            assert np.array_equal(d.nodes[key].values[i], per_blade[k].beams["blade"].points)
            ld = per_blade[k].clevis["clevis"]["flexbeam_1"]
            assert np.array_equal(d.clevis[f"blade_{k}/flexbeam_1"].values[i], np.concatenate([ld.force, ld.moment]))
    # tip displacements from each blade's own undeformed tip (the model's, turned by psi_k):
    # before the loads differ (sample 3), blade k's is blade 0's turned by psi_k
    x_tip = rt.system.layout("blade").beam.mesh.x_points[-1]
    for k in range(4):
        s = d.tip_displacement[f"blade_{k}/blade"]
        close(s.values[0], snaps[0][k].beams["blade"].displacements[-1], f"blade {k} tip displacement")
        close(d.tip[f"blade_{k}/blade"].values - s.values, np.tile(Rz(np.pi * k / 2) @ x_tip, (len(s), 1)),
              "undeformed tip")
        close(s.values[:4], d.tip_displacement["blade_0/blade"].values[:4] @ Rz(np.pi * k / 2).T, "rotated")
    assert [(ld.blade, ld.frame_id, ld.force[2]) for ld in d.loads] == [
        (k, "blade/tip/hub_aligned", 10.0 + k) for k in range(4)]
    assert d.rotor_speed is not None and len(d.rotor_speed) == len(snaps)


@pytest.mark.slow
def test_log_commands_with_four_blades(four, tmp_path):
    import csv
    from bearingless_ros.logs.tables import COLUMNS
    rec, snaps, rt = four

    def cli(*args):
        return subprocess.run([sys.executable, "-m", "bearingless_ros", "log", *args], capture_output=True,
                              text=True, cwd=ROOT)
    proc = cli("info", str(rec))
    assert proc.returncode == 0, proc.stderr
    assert "blades: 4 (blade_0, blade_1, blade_2, blade_3) at azimuths 0, 90, 180, 270 deg" in proc.stdout
    for k in range(4):
        for text in (f"/blade_{k}/beams/blade/poses", f"tip displacement blade_{k}/blade/z",
                     f"clevis blade_{k}/flexbeam_1 fx", f"hub blade_{k}/flexbeam_2 mz"):
            assert text in proc.stdout, text
    proc = cli("export", str(rec), "--csv", str(tmp_path / "csv"))
    assert proc.returncode == 0, proc.stderr
    stem = rec.stem
    for name in ("tip", "nodes", "clevis", "hub", "loads"):
        rows = list(csv.DictReader(open(tmp_path / "csv" / f"{stem}_{name}.csv")))
        assert list(rows[0])[:3] == [c for c, _ in COLUMNS[name][1]][:3]
        assert {r["blade"] for r in rows} == {"0", "1", "2", "3"}, name
    tip = list(csv.DictReader(open(tmp_path / "csv" / f"{stem}_tip.csv")))
    assert {(r["blade"], r["beam"]) for r in tip} == {(str(k), b.name) for k in range(4) for b in rt.system.beams}
    assert len(tip) == 4 * len(rt.system.beams) * len(snaps)
    row = next(r for r in tip if r["blade"] == "2" and r["beam"] == "blade")
    assert float(row["x_m"]) == snaps[0][2].beams["blade"].points[-1, 0]
    proc = cli("plot", str(rec), "--out", str(tmp_path / "plots"))
    assert proc.returncode == 0, proc.stderr
    assert {p.name for p in (tmp_path / "plots").glob("*.png")} >= {f"{stem}_{n}.png" for n in
                                                                   ("tip", "clevis", "hub", "shape", "rotor_speed")}
    proc = cli("compare", str(rec), str(rec), "--out", str(tmp_path / "cmp"))
    assert proc.returncode == 0, proc.stderr
    assert "RMS tip displacement blade_3/blade/z (m)" in proc.stdout


def test_dataframe_of_four_blades_groups_by_blade(four):
    from bearingless_ros.logs import RunLog
    rec, snaps, _ = four
    with RunLog(rec) as log:
        d = log.load()
    df = d.to_frame("clevis")
    assert list(df.columns[:3]) == ["time_s", "blade", "beam"]
    counts = df.groupby(["blade", "beam"]).size()
    assert len(counts) == 16 and set(counts) == {len(snaps)}


def test_single_blade_log_reads_as_before(tmp_path):
    from bearingless_ros.logs import RunLog
    rec, snaps, _ = _record(tmp_path, 1, steps=6)
    with RunLog(rec) as log:
        assert log.n_blades == 1
        d = log.load()
    assert d.n_blades == 1 and d.blades == {0: 0.0}
    assert sorted(d.nodes) == ["blade", "flexbeam_1", "flexbeam_2", "torque_tube"]
    assert np.array_equal(d.nodes["blade"].values[-1], snaps[-1][0].beams["blade"].points)
    assert set(d.to_frame("tip")["blade"]) == {0}


def test_docs_logs_md_is_current():
    from bearingless_ros.logs.docs import logs_reference
    assert (ROOT / "docs" / "logs.md").read_text() == logs_reference(), \
        "regenerate docs/logs.md: python tools/gen_config_docs.py"
