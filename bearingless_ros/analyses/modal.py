"""Modal analysis about a steady (deformed, rotating) state, and speed sweeps.

docs/theory.md (T50): linearise the residual about the steady
state, ``J_x dx + J_xdot dxdot = 0``; with ``dx = phi e^{s t}`` this is the
generalised eigenproblem ``J_x phi = -s J_xdot phi``.  It is solved by
shift-invert about ``sigma``: ``(J_x + sigma J_xdot)^{-1} J_xdot phi =
phi / (sigma - s)``, whose largest eigenvalues are the modes nearest the
shift.  ``J_xdot`` is singular (multipliers, and forces and moments of
undamped beams, have no rates): those directions are infinite eigenvalues
and drop out.  Damping (structural ``mu`` of the beams, snubber and axial
dampers) is in ``J_xdot``, so this is the damped eigenproblem: complex
modes, ``damping_ratio = -Re s / |s|``.

Frequencies are in the rotating hub frame (as the blade sees them); the
Coriolis and centrifugal terms come from the same residual as every other
analysis.  Modes are tracked across a speed sweep by the modal assurance
criterion (MAC) of their point displacement/rotation shapes.

A mode is named after the motion that holds the largest share of its
kinetic energy (``energy.kinetic_energy_shares``, in every beam's section
frame, relative to the rotating frame): flap (along e3, and the slope
about e2), lag (along e2, about e3), torsion (about e1) or axial (along
e1).  The kinetic energy is the whole energy of the mode whatever stiffens
it (bending, centrifugal force, hinge and pitch-link springs), so the rule
holds for a blade on a hinge as for a flexbeam.  One rule for every
output: the ``modes`` table, its CSV/JSON and fan plot, and a sweep's
columns.
"""
from __future__ import annotations

from dataclasses import dataclass, replace, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla

from ..mechanics import element as el
from ..mechanics.system import Inputs, StructuralSystem
from .energy import MODE_KINDS, kinetic_energy_shares
from .static import StaticOptions, StaticSolution, solve_static

__all__ = ["Mode", "ModalResult", "modal_analysis", "speed_sweep", "mac"]


@dataclass
class Mode:
    """One vibration mode (rotating frame).

    eigenvalue : s (1/s); the motion is Re(phi e^{s t})
    frequency_hz : damped frequency |Im s| / 2 pi (Hz)
    natural_frequency_hz : |s| / 2 pi (Hz)
    damping_ratio : -Re s / |s|
    shapes : per beam, complex (N+1, 6) point displacement (m) and rotation
        parameter (rad) amplitudes in frame a, scaled to unit largest displacement
    kind : the motion with the largest share of the mode's kinetic energy:
        flap, lag, torsion or axial (module docstring)
    energy_shares : the share of each, ``{flap, lag, torsion, axial}``
        (adding up to 1)
    """

    eigenvalue: complex
    frequency_hz: float
    natural_frequency_hz: float
    damping_ratio: float
    shapes: dict[str, np.ndarray]
    kind: str
    vector: np.ndarray = field(repr=False, default=None)
    energy_shares: dict = field(default_factory=dict)

    def shape_vector(self) -> np.ndarray:
        """All beams' point shapes stacked (for MAC)."""
        return np.concatenate([v.ravel() for v in self.shapes.values()])


@dataclass
class ModalResult:
    """Modes at one operating point, lowest frequency first.

    aperiodic : (k,) the real eigenvalues s (1/s) among those found, nearest
        the shift first (at most ``n_modes``): non-oscillating modes such as
        the Pitt-Peters inflow modes (mechanics/aerodynamics.py) or
        overdamped ones; ``aperiodic_vectors`` (n, k) their eigenvectors
        (unscaled unknowns, unit largest scaled component)
    """

    rotor_speed: float
    modes: list[Mode]
    steady: StaticSolution
    aperiodic: np.ndarray = None
    aperiodic_vectors: np.ndarray = None


def mac(a: np.ndarray, b: np.ndarray) -> float:
    """Modal assurance criterion of two complex shape vectors (0..1)."""
    num = abs(np.vdot(a, b)) ** 2
    den = np.vdot(a, a).real * np.vdot(b, b).real
    return float(num / den) if den > 0 else 0.0


def _linearisation(system: StructuralSystem, sol: StaticSolution):
    xd = np.zeros(system.n)
    _, vx, vxd = system.residual(sol.x, xd, sol.inputs, sol.q_ref, True)
    A = system.csc(vx.copy(), scaled=True)
    B = system.csc(vxd.copy(), scaled=True)
    return A, B


def _point_shapes(system: StructuralSystem, sol: StaticSolution, phi: np.ndarray) -> dict[str, np.ndarray]:
    """Linearised point kinematics of a mode: d(u, theta) at every point from
    the element rows that give the point values (``u_0 = f_F^s(0)``,
    ``u_j = -f_F^e(j-1)``), times the element part of ``phi``."""
    system.residual(sol.x, np.zeros(system.n), sol.inputs, sol.q_ref, True)
    jx = system._jx
    out = {}
    for lay in system.layouts:
        e0 = lay.elem_slice.start
        n = lay.beam.n_elements
        shp = np.zeros((n + 1, 6), dtype=complex)
        ph0 = phi[lay.elem_cols[0]]
        shp[0, 0:3] = jx[e0, el.ROW_FF_S:el.ROW_FF_S + 3] @ ph0
        shp[0, 3:6] = jx[e0, el.ROW_FM_S:el.ROW_FM_S + 3] @ ph0
        for i in range(n):
            ph = phi[lay.elem_cols[i]]
            shp[i + 1, 0:3] = -jx[e0 + i, el.ROW_FF_E:el.ROW_FF_E + 3] @ ph
            shp[i + 1, 3:6] = -jx[e0 + i, el.ROW_FM_E:el.ROW_FM_E + 3] @ ph
        out[lay.beam.name] = shp
    return out


def _named(shares: np.ndarray) -> str:
    """The kind with the largest kinetic-energy share (ties: the first in ``MODE_KINDS``)."""
    return MODE_KINDS[int(np.argmax(shares))]


def modal_analysis(system: StructuralSystem, steady: StaticSolution, n_modes: int = 8,
                   sigma: float = 0.0) -> ModalResult:
    """The ``n_modes`` modes nearest the shift ``sigma`` (1/s; 0 = lowest)
    about the steady state ``steady`` (a converged ``solve_static`` result)."""
    A, B = _linearisation(system, steady)
    n = system.n
    k = min(2 * n_modes + 6, n - 2)
    M = (A + sigma * B).tocsc()
    if n <= 100:
        w, v = sla.eig(A.toarray(), -B.toarray())
        ok = np.isfinite(w)
        s_all, vecs = w[ok], v[:, ok]
    else:
        lu = spla.splu(M, permc_spec="COLAMD")
        op = spla.LinearOperator((n, n), matvec=lambda y: lu.solve(B @ y), dtype=float)
        # a fixed start vector: ARPACK's own is drawn from a generator that
        # carries over between calls, so without it the modes of one model
        # would differ (~1e-12) with what else the process solved before
        v0 = np.random.default_rng(20240531).standard_normal(n)
        nu, vecs = spla.eigs(op, k=k, which="LM", tol=1e-10, maxiter=5000, v0=v0)
        keep = np.abs(nu) > 1e-300
        s_all, vecs = sigma - 1.0 / nu[keep], vecs[:, keep]
    # one of each conjugate pair: oscillatory modes with Im s > 0
    sel = np.where(s_all.imag > 1e-8 * np.abs(s_all))[0]
    order = sel[np.argsort(np.abs(s_all[sel].imag))][:n_modes]
    real = np.where(np.abs(s_all.imag) <= 1e-8 * np.abs(s_all))[0]
    real = real[np.argsort(np.abs(s_all[real].real - sigma))][:n_modes]
    aperiodic = s_all[real].real.copy()
    avec = np.zeros((n, len(real)))
    for m, idx in enumerate(real):             # a real vector: the phase of its largest entry taken out
        v = vecs[:, idx]
        big = v[np.argmax(np.abs(v))]
        avec[:, m] = (v / big).real if big != 0 else 0.0
    avec = avec * system.col_scale[:, None]
    system.residual(steady.x, np.zeros(n), steady.inputs, steady.q_ref, True)
    rate_jacobian = system._jxd.copy()          # element blocks of J_xdot at the steady state
    modes = []
    for idx in order:
        s = complex(s_all[idx])
        phi = vecs[:, idx] * system.col_scale
        shapes = _point_shapes(system, steady, phi)
        big = max(np.abs(v[:, 0:3]).max() for v in shapes.values())
        ref = max(shapes.values(), key=lambda v: np.abs(v[:, 0:3]).max())
        j = np.unravel_index(np.argmax(np.abs(ref[:, 0:3])), ref[:, 0:3].shape)
        norm = ref[:, 0:3][j] / abs(ref[:, 0:3][j]) * big   # unit largest displacement, real there
        shapes = {b: v / norm for b, v in shapes.items()}
        shares = kinetic_energy_shares(system, rate_jacobian, phi)
        modes.append(Mode(s, abs(s.imag) / (2 * np.pi), abs(s) / (2 * np.pi), -s.real / abs(s),
                          shapes, _named(shares), phi / norm,
                          {k: float(v) for k, v in zip(MODE_KINDS, shares)}))
    return ModalResult(steady.inputs.rotor_speed, modes, steady, aperiodic, avec)


def speed_sweep(system: StructuralSystem, speeds: np.ndarray, n_modes: int = 8,
                options: StaticOptions = StaticOptions(), load_factor: float = 1.0,
                track: bool = True, inputs: Inputs | None = None) -> list[ModalResult]:
    """Modal analyses at each rotor speed (rad/s), each steady state
    continued from the previous one; with ``track`` the modes of each speed
    are reordered to follow the previous speed's modes by MAC (a fan plot
    line is then one physical mode even where frequencies cross: the
    ``modes`` of a speed are then in branch order, not frequency order).
    ``inputs``: the operating inputs held at every speed but its rotor speed
    and load factor: pitch controls and azimuth (rad), constant hub motion
    (frame-a components)."""
    results: list[ModalResult] = []
    prev = None
    base = Inputs() if inputs is None else inputs
    for omega in speeds:
        target = replace(base, rotor_speed=float(omega), load_factor=load_factor)
        if prev is None:
            sol = solve_static(system, target, options)
        else:
            sol = solve_static(system, target, options, x0=prev.x, q_ref=prev.q_ref, start=prev.inputs)
        if not sol.report.converged:
            raise RuntimeError(f"steady state at {omega:g} rad/s did not converge: {sol.report.summary()}")
        res = modal_analysis(system, sol, n_modes=n_modes + 2 if track else n_modes)
        if track and results:
            res.modes = _track(results[-1].modes, res.modes, n_modes)
        else:
            res.modes = res.modes[:n_modes]
        results.append(res)
        prev = sol
    return results


def _track(previous: list[Mode], current: list[Mode], n: int) -> list[Mode]:
    """Order ``current`` to follow ``previous`` by best MAC (greedy)."""
    left = list(range(len(current)))
    out = []
    for p in previous[:n]:
        if not left:
            break
        scores = [mac(p.shape_vector(), current[i].shape_vector()) for i in left]
        out.append(current[left.pop(int(np.argmax(scores)))])
    return out
