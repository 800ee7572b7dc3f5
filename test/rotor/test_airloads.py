"""Distributed airloads from a stack (issue 13): interpolation, the runtime
API, the codec's decoder.  No ROS process here (test_node_airloads.py runs the
node).

References: the element means against a direct per-segment evaluation of the
trapezoid rule (exact for a linear function) written out here; the airloads
against the same loads given as ``distributed_loads`` in the model file
(identical element arrays, and the same steady and time-domain solution);
the decoder against rclpy's own serialisation of ``sensor_msgs/PointCloud2``.
"""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import yaml

from testkit import ROOT

from bearingless_ros.analyses.dynamics import Integrator, TimeOptions
from bearingless_ros.configuration.model_config import build_system, load_config
from bearingless_ros.mechanics.distributed import element_means
from bearingless_ros.mechanics.system import Inputs
from bearingless_ros.rotor import InputError, RotorRuntime

SMALL = ROOT / "test" / "data" / "small_rotor.yaml"


def _reference_means(s_nodes, s, v):
    """Element means by adaptive quadrature (scipy ``quad``, the stations as
    breakpoints) of the distribution evaluated point by point: linear
    between the stations, zero outside, the right-hand value at a jump."""
    from scipy.integrate import quad

    def at(x, c):
        if x < s[0] or x > s[-1]:
            return 0.0
        j = min(int(np.searchsorted(s, x, side="right")) - 1, len(s) - 2)
        while s[j + 1] == s[j]:
            j += 1
        return v[j, c] + (v[j + 1, c] - v[j, c]) * (x - s[j]) / (s[j + 1] - s[j])
    out = np.zeros((len(s_nodes) - 1, v.shape[1]))
    for i in range(len(s_nodes) - 1):
        a, b = s_nodes[i], s_nodes[i + 1]
        inside = [x for x in s if a < x < b]
        for c in range(v.shape[1]):
            out[i, c] = quad(at, a, b, args=(c,), points=inside or None, epsabs=1e-14, epsrel=1e-13,
                             limit=200)[0] / (b - a)
    return out


def test_element_means_are_the_exact_means_of_the_piecewise_linear_load(rng):
    """Random stations (with a jump: two equal stations, and partial cover of
    the beam: zero outside the stations), random values: the element means
    equal adaptive quadrature of the distribution to 1e-10 (relative to the
    largest value), and the beam's resultant sum(mean * element length)
    equals the integral of the distribution (trapezoids) to 1e-12."""
    s_nodes = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 0.3, 12))])
    L = s_nodes[-1]
    s = np.sort(rng.uniform(0.1 * L, 0.9 * L, 15))
    s = np.insert(s, 7, s[7])                      # a jump at s[7]
    v = rng.normal(size=(len(s), 6))
    got = element_means(s_nodes, s, v[:, :3], v[:, 3:])
    ref = _reference_means(s_nodes, s, v)
    assert np.abs(got - ref).max() <= 1e-10 * np.abs(v).max()
    total = np.sum(got * np.diff(s_nodes)[:, None], axis=0)
    integral = np.sum(0.5 * np.diff(s)[:, None] * (v[:-1] + v[1:]), axis=0)
    assert np.abs(total - integral).max() <= 1e-12 * np.abs(integral).max()
    # a linear load over the whole beam: each element gets its centre value
    lin = element_means(s_nodes, np.array([0.0, L]), np.array([[1.0, 0, 0], [1.0 + 2.0 * L, 0, 0]]), np.zeros((2, 3)))
    assert np.allclose(lin[:, 0], 1.0 + 2.0 * 0.5 * (s_nodes[:-1] + s_nodes[1:]), rtol=0, atol=1e-13)
    # fewer than two stations: no load
    assert not element_means(s_nodes, [0.5], np.ones((1, 3)), np.ones((1, 3))).any()


# the airloads of the equivalence tests, in both frames, and their model-file twin
def _blade_follower(s):
    """Linear follower load on the blade: force (N/m), moment (N m/m) at s (m)."""
    f = np.column_stack([0.5 + 0.0 * s, 3.0 + 2.0 * s, 40.0 - 10.0 * s])
    m = np.column_stack([5.0 - s, 0.2 + 0.0 * s, 0.5 * s])
    return f, m


FLEX_RANGE = (0.1, 0.3)                       # element boundaries of flexbeam_1 (3 elements of 0.1 m)
FLEX_F, FLEX_M = (2.0, -1.0, 60.0), (0.0, 2.0, 0.0)


def _send_airloads(rt, blade=0):
    s = np.linspace(0.0, 1.6, 5)
    f, m = _blade_follower(s)
    rt.set_airloads("blade", s, f, m, "blade/section", blade=blade)
    s2 = np.array(FLEX_RANGE)
    rt.set_airloads("flexbeam_1", s2, np.array([FLEX_F] * 2), np.array([FLEX_M] * 2), "rotor_hub", blade=blade)


def model_with_distributed_loads(path=SMALL) -> dict:
    """The model file with the airloads of ``_send_airloads`` as
    ``distributed_loads``: the blade's linear load as one uniform entry per
    element (the mean of a linear load over an element is its value at the
    centre), the flexbeam's as one uniform entry on its range."""
    data = copy.deepcopy(yaml.safe_load(path.read_text()))
    beams = {b["name"]: b for b in data["beams"]}
    n = beams["blade"]["geometry"]["elements"]
    sc = (np.arange(n) + 0.5) * 1.6 / n
    f, m = _blade_follower(sc)
    beams["blade"]["distributed_loads"] = [
        {"force": [float(v) for v in f[i]], "moment": [float(v) for v in m[i]], "follower": True,
         "s_range": [float(sc[i] - 1e-6), float(sc[i] + 1e-6)]} for i in range(n)]
    beams["flexbeam_1"]["distributed_loads"] = [{"force": list(FLEX_F), "moment": list(FLEX_M), "follower": False,
                                                 "s_range": list(FLEX_RANGE)}]
    return data


def _write(tmp_path, data, name="model.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return p


def _runtime(path, **kw):
    system_opts = dict(rho_inf=0.6, tolerance=1e-11, convergence="checked")
    return RotorRuntime.from_config(load_config(path), 0.001, rotor_acceleration=30.0, max_rotor_speed=30.0,
                                    initial_speed=20.0, options=TimeOptions(**system_opts), **kw)


def test_airloads_equal_model_file_distributed_loads(tmp_path):
    """Airloads set through the runtime (follower on the blade, dead on a
    range of flexbeam_1) act as the model file's ``distributed_loads`` twin:
    a time run from the runtime's steady start with them held from t = 0
    equals the twin's integration from the same start step for step (1e-9 m,
    N), the elements hold the twin's distributed loads (1e-12 N/m, N m/m,
    added to the file's own), and an empty distribution gives back the model
    file's loads exactly."""
    from bearingless_ros.analyses.results import beam_results, clevis_loads
    twin = _write(tmp_path, model_with_distributed_loads())
    rt = _runtime(SMALL)
    plain = _runtime(SMALL)
    sys_b, _, _ = build_system(load_config(twin))
    integ = rt.integrator
    ref = Integrator(sys_b, integ.x, integ.xdot, integ.q_ref, Inputs(rotor_speed=20.0), sys_b.point_loads, 0.0,
                     integ.options)
    _send_airloads(rt)
    for k in range(1, 6):
        rt.advance(0.01 * k)
        plain.advance(0.01 * k)
        ref.run(0.001, 10)
        snap = rt.snapshot()
        states = sys_b.point_states(ref.x, ref.q_ref)
        pts = beam_results(sys_b, ref.x, ref.q_ref, states)["blade"].points
        assert np.abs(snap.beams["blade"].points - pts).max() < 1e-9
        f_ref = clevis_loads(sys_b, ref.x, ref.q_ref, states)["clevis"]["flexbeam_1"].force
        assert np.abs(snap.clevis["clevis"]["flexbeam_1"].force - f_ref).max() < 1e-9 * np.abs(f_ref).max()
    assert np.abs(plain.snapshot().beams["blade"].points - pts).max() > 1e-4      # the airloads did act
    for k in range(4):
        assert np.abs(rt.system.dist_loads[k] - sys_b.dist_loads[k]).max() <= 1e-12
    # an empty distribution removes them: back to the model file's own loads
    sys_file, _, _ = build_system(load_config(SMALL))
    for beam in ("blade", "flexbeam_1"):
        assert rt.set_airloads(beam, [], np.zeros((0, 3)), np.zeros((0, 3))) == 0
    rt.advance(0.06)
    for k in range(4):
        assert np.array_equal(rt.system.dist_loads[k], sys_file.dist_loads[k])
    assert rt.airloads("blade") is None and rt.status.applied_airloads == 4
    rt.close()
    plain.close()


def test_airloads_add_to_the_model_files_loads_and_turn_with_the_blade(tmp_path):
    """On a 3-blade rotor whose file already has a distributed load: blade
    1's airloads are added to the file's load (not replacing it); a dead
    airload in rotor_hub components reaches blade 1 turned by Rz(-120 deg)
    into its own frame, a follower one unchanged; blade 0 and 2 keep the
    file's loads.  Reference: the file's arrays plus the airloads turned with
    numpy here; exact to 1e-12."""
    data = yaml.safe_load(SMALL.read_text())
    data["rotor"]["blades"] = 3
    blade = next(b for b in data["beams"] if b["name"] == "blade")
    blade["distributed_loads"] = [{"force": [0.0, 0.0, 7.0], "follower": False}]
    path = _write(tmp_path, data)
    rt = _runtime(path)
    file_loads = [a.copy() for a in rt.system.dist_loads]
    sl = rt.system.layout("blade").elem_slice
    L = rt.system.beams[rt.system.beam_index["blade"]].length
    f = np.array([[10.0, 20.0, 30.0], [10.0, 20.0, 30.0]])
    m = np.array([[1.0, -2.0, 0.5], [1.0, -2.0, 0.5]])
    rt.set_airloads("blade", [0.0, L], f, m, "rotor_hub", blade=1)
    rt.advance(0.001)
    psi = 2 * math.pi / 3
    Rt = np.array([[math.cos(psi), math.sin(psi), 0.0], [-math.sin(psi), math.cos(psi), 0.0], [0, 0, 1.0]])
    b1 = rt.blades[1].system.dist_loads
    assert np.abs(b1[0][sl] - (file_loads[0][sl] + Rt @ f[0])).max() <= 1e-12
    assert np.abs(b1[1][sl] - (file_loads[1][sl] + Rt @ m[0])).max() <= 1e-12
    for k in (0, 2):
        assert all(np.array_equal(a, b) for a, b in zip(rt.blades[k].system.dist_loads, file_loads))
    rt.set_airloads("blade", [0.0, L], 2 * f, m, "rotor_hub", blade=1)
    rt.set_airloads("blade", [0.0, L], f, m, "blade/section", blade=1)        # replaces both dead ones
    rt.advance(0.002)
    assert np.array_equal(b1[0], file_loads[0]) and np.abs(b1[2][sl] - f[0]).max() <= 1e-12
    assert rt.blades[1].status.superseded_airloads == 1 and rt.status.applied_airloads == 2
    rt.close()


def test_bad_airloads_are_rejected_counted_and_the_previous_ones_stay():
    """Every kind of bad distribution raises InputError with its reason and is
    counted (status.rejected_airloads); the distribution in effect before
    stays; exactly at the limits is accepted."""
    rt = _runtime(SMALL, max_airload_force=100.0, max_airload_moment=10.0, max_airload_points=8)
    z = np.zeros((2, 3))
    good_f = np.array([[0.0, 60.0, 80.0], [0.0, 0.0, 100.0]])                # |f| = 100 N/m: at the limit
    assert rt.set_airloads("blade", [0.0, 1.6], good_f, np.array([[0, 0, 10.0], [6.0, 8.0, 0]]), "blade/section") == 2
    nan = float("nan")
    cases = [
        ("unknown_target", dict(beam="rotor")),
        ("no_such_blade", dict(blade=1)),
        ("unknown_frame", dict(frame="blade/tip")),
        ("unknown_frame", dict(frame="flexbeam_1/section")),
        ("unknown_frame", dict(frame="")),
        ("bad_layout", dict(force=np.zeros((3, 3)))),
        ("bad_layout", dict(s=np.zeros((2, 1)))),
        ("non_finite", dict(s=[0.0, nan])),
        ("non_finite", dict(force=np.array([[0.0, 0.0, math.inf], [0.0, 0.0, 0.0]]))),
        ("non_finite", dict(moment=np.array([[nan, 0.0, 0.0], [0.0, 0.0, 0.0]]))),
        ("out_of_range", dict(s=[1.0, 0.5])),                                  # decreasing
        ("out_of_range", dict(s=[-0.01, 1.0])),                                # before the beam
        ("out_of_range", dict(s=[0.0, 1.6 + 1e-6])),                           # beyond its end
        ("out_of_range", dict(s=[0.5], force=np.zeros((1, 3)), moment=np.zeros((1, 3)))),
        ("over_limit", dict(force=np.array([[0.0, 0.0, math.nextafter(100.0, 1e9)], [0.0, 0.0, 0.0]]))),
        ("over_limit", dict(moment=np.array([[0.0, 0.0, 0.0], [0.0, 10.5, 0.0]]))),
        ("over_limit", dict(force=np.array([[1e300, 1e300, 0.0], [0.0, 0.0, 0.0]]))),
        ("over_limit", dict(s=np.linspace(0, 1, 9), force=np.zeros((9, 3)), moment=np.zeros((9, 3)))),
    ]
    for reason, kw in cases:
        args = dict(beam="blade", s=[0.0, 1.6], force=z, moment=z, frame="blade/section", blade=0)
        args.update(kw)
        with pytest.raises(InputError) as exc:
            rt.set_airloads(args["beam"], args["s"], args["force"], args["moment"], args["frame"], blade=args["blade"])
        assert exc.value.reason == reason, (reason, kw, str(exc.value))
    want = {}
    for reason, _ in cases:
        want[reason] = want.get(reason, 0) + 1
    want.pop("no_such_blade")                    # a rotor-level rejection: not a blade's airloads
    assert rt.status.rejected_airloads == want
    assert rt.status.rejected_by_reason["no_such_blade"] == 1
    d = rt.airloads("blade")
    assert d is not None and np.array_equal(d.force, good_f) and d.follower
    assert rt.airloads("flexbeam_1") is None


def test_airloads_the_solver_diverges_with_are_rejected_and_the_run_goes_on():
    """An airload distribution that makes the solver diverge (10 MN/m on the
    blade, allowed by a raised limit) is rejected after the fact
    (``diverged``), the distribution before it is back in effect, and the
    batch is taken again without it: the run goes on (reference: the runtime's
    rules in ``advance``)."""
    rt = _runtime(SMALL, max_airload_force=1e9)
    s = [0.0, 1.6]
    small = np.array([[0.0, 0.0, 20.0], [0.0, 0.0, 20.0]])
    rt.set_airloads("blade", s, small, np.zeros((2, 3)))
    rt.advance(0.01)
    rt.set_airloads("blade", s, np.array([[0.0, 0.0, 1e7], [0.0, 0.0, 1e7]]), np.zeros((2, 3)))
    steps = rt.advance(0.02)
    st = rt.status
    assert steps == 10 and rt.time == pytest.approx(0.02)
    assert st.rejected_airloads == {"diverged": 1} and st.failures >= 1
    assert "beams/blade/airloads" in st.last_recovery
    assert np.array_equal(rt.airloads("blade").force, small)
    assert np.abs(rt.system.dist_loads[0][rt.system.layout("blade").elem_slice][:, 2] - 20.0).max() < 1e-12


def test_follower_airloads_need_no_new_jacobian_entries():
    """The Newton matrix leaves out entries the model makes identically zero
    (``jacobian_support``), found without airloads; follower airloads
    (A f_B, A m_B) only touch entries that the element's own A F, A M already
    fill, so the support with random airloads on every beam is the same."""
    a, _, _ = build_system(load_config(SMALL))
    b, _, _ = build_system(load_config(SMALL))
    rng = np.random.default_rng(7)
    for beam in b.beams:
        b.set_airloads(beam.name, rng.normal(scale=100.0, size=(beam.n_elements, 12)))
    assert np.array_equal(a.jacobian_support(), b.jacobian_support())


# ---------------------------------------------------------------------- codec
rclpy = pytest.importorskip("rclpy")
from rclpy.serialization import serialize_message  # noqa: E402
from sensor_msgs.msg import PointCloud2, PointField  # noqa: E402

from bearingless_ros import codec  # noqa: E402

F64, F32 = PointField.FLOAT64, PointField.FLOAT32


def airload_cloud(s, f, m, frame="rotor_hub", *, names=None, offsets=None, datatypes=None, point_step=None,
                  big=False, height=1, row_pad=0, row_step=None, data_len=None, counts=None) -> PointCloud2:
    """A PointCloud2 with the airload table in any layout (rclpy message)."""
    cols = {"s": np.asarray(s, float), "fx": f[:, 0], "fy": f[:, 1], "fz": f[:, 2],
            "mx": m[:, 0], "my": m[:, 1], "mz": m[:, 2], "x": np.arange(len(s), dtype=float)}
    names = names or ["s", "fx", "fy", "fz", "mx", "my", "mz"]
    offsets = offsets or [8 * i for i in range(len(names))]
    datatypes = datatypes or [F64] * len(names)
    item = max(o + 8 for o in offsets)
    point_step = point_step or item
    n = len(s)
    width = n // height
    e = ">" if big else "<"
    first = [i for i, k in enumerate(names) if k not in names[:i]]          # a repeated field: its first place
    dt = np.dtype({"names": [names[i] for i in first],
                   "formats": [e + ("f8" if datatypes[i] == F64 else "f4") for i in first],
                   "offsets": [offsets[i] for i in first], "itemsize": max(point_step, item)})
    a = np.zeros(n, dt)
    for k in dt.names:
        a[k] = cols[k]
    rows = [b"".join(p.tobytes()[:point_step] for p in a[r * width:(r + 1) * width]) + bytes(row_pad)
            for r in range(height)]
    msg = PointCloud2(height=height if n else 0, width=width, is_bigendian=big, point_step=point_step,
                      row_step=row_step if row_step is not None else point_step * width + row_pad, is_dense=True)
    msg.header.frame_id = frame
    msg.fields = [PointField(name=k, offset=o, datatype=t, count=(counts or {}).get(k, 1))
                  for k, o, t in zip(names, offsets, datatypes)]
    data = b"".join(rows)
    msg.data = data if data_len is None else (data + bytes(max(0, data_len - len(data))))[:data_len]
    return msg


def test_read_airloads_decodes_every_valid_layout(rng):
    """Fields in any order and at any offsets, extra fields, padding in a
    point and at the end of each row, several rows, big-endian data: the
    decoded stations, forces and moments equal the values put in (exact);
    an empty cloud is empty."""
    n = 12
    s = np.sort(rng.uniform(0, 1.6, n))
    f, m = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    layouts = [
        dict(),
        dict(names=["x", "mz", "s", "fy", "fx", "my", "fz", "mx"], offsets=[0, 8, 20, 28, 40, 48, 56, 64],
             point_step=80),
        dict(big=True),
        dict(height=3, row_pad=5),
        dict(height=4, big=True, names=["s", "fx", "fy", "fz", "mx", "my", "mz", "x"],
             offsets=[0, 8, 16, 24, 32, 40, 48, 60], datatypes=[F64] * 7 + [F32], point_step=64),
    ]
    for kw in layouts:
        stamp, frame, s2, f2, m2 = codec.read_airloads(serialize_message(airload_cloud(s, f, m, "blade/section", **kw)))
        assert frame == "blade/section"
        assert np.array_equal(s2, s) and np.array_equal(f2, f) and np.array_equal(m2, m), kw
    _, frame, s0, f0, m0 = codec.read_airloads(serialize_message(airload_cloud([], np.zeros((0, 3)),
                                                                              np.zeros((0, 3)))))
    assert frame == "rotor_hub" and s0.shape == (0,) and f0.shape == (0, 3) and m0.shape == (0, 3)
    assert codec.read_airloads(serialize_message(PointCloud2()))[2].shape == (0,)


def test_read_airloads_rejects_bad_layouts_and_malformed_bytes(rng):
    """A PointCloud2 that is not an airload table raises LayoutError (a field
    missing, twice, of another datatype or count, outside the point,
    overlapping another; row_step or data size inconsistent); bytes that are
    not a PointCloud2 raise WireError (not LayoutError)."""
    n = 4
    s = np.linspace(0, 1, n)
    f = m = np.zeros((n, 3))
    bad = [
        dict(names=["s", "fx", "fy", "fz", "mx", "my"], offsets=[0, 8, 16, 24, 32, 40]),       # mz missing
        dict(names=["s", "fx", "fy", "fz", "mx", "my", "mz", "s"], offsets=[0, 8, 16, 24, 32, 40, 48, 56]),
        dict(datatypes=[F64] * 6 + [F32]),
        dict(counts={"fy": 3}),
        dict(point_step=52, data_len=4 * 52),                   # mz at 48 does not fit
        dict(offsets=[0, 8, 16, 24, 32, 36, 48], point_step=56),                  # mx, my overlap
        dict(row_step=40),                                      # less than width x point_step
        dict(data_len=4 * 56 - 8),                              # data shorter than height x row_step
        dict(data_len=4 * 56 + 8),
    ]
    for kw in bad:
        with pytest.raises(codec.LayoutError):
            codec.read_airloads(serialize_message(airload_cloud(s, f, m, **kw)))
    good = serialize_message(airload_cloud(s, f, m))
    for data in (good[:40], good[:-1], b"\x00\x01\x00\x00\x07", b"\x01\x02\x03", good[:4] + bytes(200)):
        with pytest.raises(codec.WireError) as exc:
            codec.read_airloads(data)
        assert not isinstance(exc.value, codec.LayoutError)
