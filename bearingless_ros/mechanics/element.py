"""The mixed-form beam element (docs/theory.md (T9) – (T16)): residual and exact Jacobian.

One function, ``element_residuals``, evaluates every element of every beam of a
model in one compiled loop and, on request, the exact derivatives of the
residual with respect to the element unknowns ``x`` and their rates ``xdot``.
Statics, steady rotation, modal linearisation and time integration all call
this one function: static = rates zero, steady = rates zero with ``omega``,
dynamics = rates from the integrator.  Nothing here is written per analysis.

Element unknowns (T9), per element, hub-frame *a* or section frame *B*::

    x[0:3]   u      displacement of the element centre (a), m
    x[3:6]   theta  WM rotation parameters (a chart, see rotations.py)
    x[6:9]   F      internal force (B), N
    x[9:12]  M      internal moment (B), N m
    x[12:15] P      linear momentum per length (B), kg m/s / m
    x[15:18] H      angular momentum per length (B), kg m^2/s / m

Residual rows per element (``s`` = start point side, ``e`` = end point side)::

    0:3 f_u^s   3:6 f_psi^s   6:9 f_F^s   9:12 f_M^s
    12:15 f_u^e 15:18 f_psi^e 18:21 f_F^e 21:24 f_M^e
    24:27 f_P   27:30 f_H

Signs.  The point equations (T18) read ``sum of element end
contributions + external load = 0``; with that the end contributions are

* ``f_u^{s,e}   = +/- A F + fbar - h G_P``
* ``f_psi^{s,e} = +/- A M + mbar + h A (e1 + gamma) x F - h G_H``
* ``f_F^{s,e}   = +/- u - h (A (e1 + gamma) - C^{ab} e1)``
* ``f_M^{s,e}   = +/- theta - h Q^{-1} C^{ab} kappa``

with ``h = Delta L / 2``, ``A = C^T C^{ab} = R0 R(theta) C^{ab}`` (B to a;
``R0`` the element's chart: its rows ``f_M`` hold point rotations in the
element's chart, which the assembly turns into the point's chart),
``(gamma, kappa) = S (F, M)`` and the inertial terms (Hodges 1990, Eq. 3)

* ``G_P = omega~ A P + d/dt(A P)``,
* ``G_H = omega~ A H + d/dt(A H) + A V~ P``,
* ``d/dt(A X) = R0 R (w x C^{ab} X) + A Xdot`` with ``w = Q theta_dot``.

Writing the rate of ``A`` through ``Q`` keeps every Jacobian first order in the
rotation derivatives (no second derivatives of ``R``).  The sign flip against
the older note's ``f_u = -/+ ...`` (docs/theory.md (T10)) is deliberate and checked by the
tests: with it an end load ``P e1`` gives internal ``F = P e1`` and the root
point's external load ``F_hat_1 = -P e1``.

The element-centre equations use the momenta as unknowns (T9) and
impose the sectional mass law on the kinematic velocities (T8), giving (T15)::

    V     = A^T (omega~ (r + u) + u_dot)            (B)
    Omega = A^T omega + C^{abT} Q theta_dot         (B)
    f_P = P - M11 V - M12 Omega,  f_H = H - M21 V - M22 Omega

which stays well posed for massless parts (then ``P = H = 0``).

Distributed loads per unit length: dead ``f, m`` (a), follower ``f_B, m_B``
(B), and gravity ``g`` (a) acting on ``mu`` at the mass centre, lumped half to
each end (``fbar = h (f + mu g + A f_B)``, ``mbar = h (m + A m_B + (A mu xi) x g)``).

Structural damping (docs/theory.md (T32), (T33), BeamDyn's ``mu``).  The sectional law
is Kelvin-Voigt, stiffness proportional: the stress resultants that load the
section are ``(F, M)_total = K eps + D K eps_dot`` with ``eps = (gamma,
kappa)``, ``K = S^-1`` and ``D = diag(mu_1..mu_6)`` (s), i.e. the issue's
"damping stresses = mu . K . eps_dot" in BeamDyn's order (``K`` is what BeamDyn
and the issue call ``S``; here ``S`` is the compliance).  In this mixed form the
unknowns ``F, M`` are taken as the *elastic* resultants, so the strain stays
exactly ``eps = S (F, M)`` (compatibility rows unchanged) and its rate is
``eps_dot = S (F_dot, M_dot)``; then ``D K eps_dot = D (F_dot, M_dot)`` and the
total resultants are simply::

    F_t = F + mu_F * F_dot,   M_t = M + mu_M * M_dot      (componentwise, B)

which replace ``F, M`` in the equilibrium rows ``f_u, f_psi`` (``+/- A F_t``,
``+/- A M_t``, ``h A (e1 + gamma) x F_t``).  This is exact Kelvin-Voigt (no
``mu omega << 1`` approximation of the older note's second option, no extra unknowns):
``F_dot`` is the rate of B-frame components, so the damping vanishes in a
rigid motion and in any steady state, and for a scalar ``mu`` the linearised
system is ``M q'' + mu K q' + K q = 0``: modal damping ``zeta_i = mu omega_i /
2`` exactly.  The sectional ``F, M`` reported by the results are the elastic
part; joint multipliers and reactions carry the total.  With a 6-vector ``mu``
and a strongly coupled ``K`` the dissipation ``eps_dot . D K eps_dot`` is not
guaranteed positive (as in BeamDyn); a scalar ``mu`` always dissipates.
Elements whose ``mu`` is all zero skip the rate terms.

Hub (fuselage) motion (docs/theory.md (T34) – (T36)).  Frame a may move beyond the
spin: ``omega`` is its full angular velocity (spin ``Omega e3`` plus the body
rate of the shaft, a components), which the ``omega~`` terms and ``V, Omega``
above already take as any 3-vector.  The origin's linear motion does not enter
``V``: with ``V`` measured from the moving origin, the inertial terms of the
origin velocity ``v_O`` add exactly ``mu a_O`` to ``G_P`` and ``mu xi x a_O``
to ``G_H`` (the ``V~ P`` and ``d/dt(A P)`` parts of ``v_O`` cancel; Galilean
invariance), i.e. the origin's inertial acceleration ``a_O`` is a gravity
``-a_O``, which the assembly adds to ``gravity``: one term, written once.
The rate of ``omega`` enters through ``d/dt(A P)``: in time integration the
integrator differentiates the momenta, which carry ``omega(t)`` through the
centre equations, so nothing is added; analyses without rates (static,
steady, modes about a steady state) pass the frame's angular acceleration
``alpha`` (a components), which adds the explicit part of the momentum
rates::

    G_P += A M11 A^T (alpha x (r + u)) + A M12 A^T alpha
    G_H += A M21 A^T (alpha x (r + u)) + A M22 A^T alpha

(the mass law ``P, H = M (V, Omega)`` differentiated at a frozen state).
``alpha`` all zero skips the term.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .linalg3 import cross as _cross
from .linalg3 import mm as _mm
from .linalg3 import mtv as _mtv
from .linalg3 import mv as _mv
from .aerodynamics import section_airloads, tip_loss_factor
from .rotations import q_into, q_inverse_into, rotation_into

__all__ = [
    "N_ELEMENT_UNKNOWNS",
    "N_ELEMENT_ROWS",
    "element_residuals",
    "jacobian_pattern",
    "U", "THETA", "F", "M", "P", "H",
    "ROW_FU_S", "ROW_FPSI_S", "ROW_FF_S", "ROW_FM_S",
    "ROW_FU_E", "ROW_FPSI_E", "ROW_FF_E", "ROW_FM_E",
    "ROW_FP", "ROW_FH",
]

N_ELEMENT_UNKNOWNS = 18
N_ELEMENT_ROWS = 30

U, THETA, F, M, P, H = 0, 3, 6, 9, 12, 15
ROW_FU_S, ROW_FPSI_S, ROW_FF_S, ROW_FM_S = 0, 3, 6, 9
ROW_FU_E, ROW_FPSI_E, ROW_FF_E, ROW_FM_E = 12, 15, 18, 21
ROW_FP, ROW_FH = 24, 27


@njit(cache=True, error_model="numpy", inline="always")
def _momentum_rate(A, Rt, Cab, omega, w, X, Xdot, out, s1, s2):
    """``out = omega~ A X + d/dt(A X)`` with ``d/dt(A X) = Rt (w x C^ab X) + A Xdot``:
    the inertial rate of a sectional momentum ``X`` (the G_P, G_H terms of (T14))."""
    _mv(A, X, s1)
    _cross(omega, s1, out)
    _mv(Cab, X, s1)
    _cross(w, s1, s2)
    _mv(Rt, s2, s1)
    for a in range(3):
        out[a] += s1[a]
    _mv(A, Xdot, s1)
    for a in range(3):
        out[a] += s1[a]


@njit(cache=True, error_model="numpy", inline="always")
def _momentum_rate_dtheta(dA_k, dRt_k, Rt, omega, w, dw, CX, X, Xdot, out, s1, s2):
    """d/d theta_k of ``_momentum_rate`` (``w = Q theta_dot`` depends on theta
    through Q: ``dw = dQ_k theta_dot``; ``CX = C^ab X``)."""
    _mv(dA_k, X, s1)
    _cross(omega, s1, out)
    _cross(w, CX, s2)
    _mv(dRt_k, s2, s1)
    for a in range(3):
        out[a] += s1[a]
    _cross(dw, CX, s2)
    _mv(Rt, s2, s1)
    for a in range(3):
        out[a] += s1[a]
    _mv(dA_k, Xdot, s1)
    for a in range(3):
        out[a] += s1[a]


@njit(cache=True, error_model="numpy", inline="always")
def _mass_times(Ms, Vv, Ov, outP, outH):
    """``(outP, outH) = Ms (Vv, Ov)``: the sectional mass law of (V, Omega)."""
    for a in range(3):
        sp = 0.0
        sh = 0.0
        for b in range(3):
            sp += Ms[a, b] * Vv[b] + Ms[a, b + 3] * Ov[b]
            sh += Ms[a + 3, b] * Vv[b] + Ms[a + 3, b + 3] * Ov[b]
        outP[a] = sp
        outH[a] = sh


@njit(cache=True, error_model="numpy")
def element_residuals(x, xdot, frames, compliance, mass, half_lengths, centres,
                      f_dead, m_dead, f_follower, m_follower, first_mass_moment,
                      R0, omega, gravity, load_factor, want_jacobian, res, jac_x, jac_xdot, damping,
                      alpha, aero_sec, aero_tab, air_w, aero_out, air_dz):
    """Residuals (n, 30) and, if ``want_jacobian``, ``d res / d x`` and
    ``d res / d xdot`` (n, 30, 18) of ``n`` elements ((T10) – (T16)).

    Parameters
    ----------
    x, xdot : (n, 18) element unknowns and their rates (frame-a time rates).
    frames : (n, 3, 3) ``C^{ab}`` at element centres.
    compliance, mass : (n, 6, 6) sectional compliance ``S`` and mass matrix.
    half_lengths : (n,) ``h = Delta L / 2`` (m).
    centres : (n, 3) undeformed element-centre positions ``r`` (a, m).
    f_dead, m_dead : (n, 3) dead distributed force (N/m) and moment (N m/m), a.
    f_follower, m_follower : (n, 3) follower distributed loads, B components.
    first_mass_moment : (n, 3) ``mu xi`` (kg), B components.
    R0 : (>= n, 3, 3) reference rotation of each element's rotation chart
        (row i for element i; docs/theory.md, "Frames and sign conventions").
    omega : (3,) angular velocity of frame a (rad/s), a components.
    gravity : (3,) gravitational acceleration (m/s^2), a components.
    load_factor : multiplies the distributed loads and gravity.
    res, jac_x, jac_xdot : outputs, overwritten.
    damping : (n, 6) structural damping coefficients ``mu`` (s) per strain
        component (gamma_1..3, kappa_1..3); all zero = undamped ((T32),
        see "Structural damping" in the module docstring).
    alpha : (3,) angular acceleration of frame a (rad/s^2), a components,
        for analyses whose rates do not carry it (static/steady: see "Hub
        motion" in the module docstring); zeros skip the term.
    aero_sec : (n, AERO_SECTION_N) aerodynamic section data per element
        (``aerodynamics.py``; column 0 zero: no air loads on the element).
    aero_tab : (m, 4) airfoil tables (alpha, c_l, c_d, c_m rows) the section
        data point into (columns 9, 10; ``aerodynamics.section_airloads``).
    air_w : (4,) air density (kg/m^3) and the uniform air velocity w (a, m/s).
    air_dz : (n,) per element, added to w's hub-z component (m/s): minus the
        local induced velocity of a non-uniform inflow (Pitt-Peters,
        ``aerodynamics.pitt_peters_induced``); zeros otherwise.  The
        derivatives by ``w_z`` in ``aero_out`` are also those by it.
    aero_out : (n, AERO_OUT_N) output: per aerodynamic element the air
        load's resultant force and moment (a) and the derivatives the
        inflow equation needs (``aerodynamics.inflow_equation``).
    """
    n = x.shape[0]
    if want_jacobian:
        jac_x[:] = 0.0
        jac_xdot[:] = 0.0

    # the work vectors and matrices: rows of three arrays, one allocation each (an allocation
    # costs about 50 ns, and there were 76 per call)
    _v3 = np.empty((58, 3))
    _m33 = np.empty((11, 3, 3))
    _m333 = np.empty((5, 3, 3, 3))
    Rl = _m33[0]
    dRl = _m333[0]
    Rt = _m33[1]
    A = _m33[2]
    dRt = _m333[1]
    dA = _m333[2]
    tmp33 = _m33[3]
    Qi = _m33[4]
    dQi = _m333[3]
    Q = _m33[5]
    dQ = _m333[4]
    gam = _v3[0]
    kap = _v3[1]
    e1g = _v3[2]
    AF = _v3[3]
    AM = _v3[4]
    c = _v3[5]
    Ac = _v3[6]
    Ae = _v3[7]
    Cabk = _v3[8]
    QCk = _v3[9]
    w = _v3[10]
    ru = _v3[11]
    vv = _v3[12]
    V = _v3[13]
    Om = _v3[14]
    Cw = _v3[15]
    CP = _v3[16]
    CH = _v3[17]
    GP = _v3[18]
    GH = _v3[19]
    VxP = _v3[20]
    fl = _v3[21]
    ml = _v3[22]
    t1 = _v3[23]
    t2 = _v3[24]
    t3 = _v3[25]
    t4 = _v3[26]
    dV = _m33[6]      # column k: dV/dtheta_k
    dVu = _m33[7]     # column j: dV/du_j
    dOm = _m33[8]
    dw = _v3[27]
    ej = _v3[28]
    Axi = _v3[29]
    Ft = _v3[30]           # total force F + mu_F * F_dot (elastic + damping), B
    Mt = _v3[31]           # total moment M + mu_M * M_dot, B
    # explicit frame angular acceleration (hub motion, steady analyses)
    accelerating = alpha[0] != 0.0 or alpha[1] != 0.0 or alpha[2] != 0.0
    weighty = gravity[0] != 0.0 or gravity[1] != 0.0 or gravity[2] != 0.0
    bet = _v3[32]          # alpha x (r + u), a
    dVa = _v3[33]          # A^T beta: velocity rate from alpha, B
    dOa = _v3[34]          # A^T alpha, B
    Pe = _v3[35]           # explicit momentum rates M (dVa, dOa), B
    He = _v3[36]
    zero3 = np.zeros(3)
    # built-in aerodynamics ((T37) – (T40), aerodynamics.py)
    rho = air_w[0]
    wair = _v3[37]         # the element's air velocity w (a): uniform part plus air_dz
    dch = _v3[38]          # chord direction (B)
    r34 = _v3[39]          # 3/4-chord point (B)
    AtW = _v3[40]
    Wv = _v3[41]           # air velocity relative to the 3/4-chord point (B)
    dWv = _v3[42]
    fB = _v3[43]
    mB = _v3[44]
    dfW = _m33[9]
    dmW = _m33[10]
    fa = _v3[45]           # A f_B, A m_B (a)
    ma = _v3[46]
    dfa = _v3[47]
    dma = _v3[48]
    s5 = _v3[49]
    s6 = _v3[50]
    fL = _v3[51]           # the lift's part of fB, mB before the tip-loss factor (B)
    mL = _v3[52]
    Wa = _v3[53]           # A W (a)
    gFa = _v3[54]          # dF/dWa of the tip-loss factor
    gFB = _v3[55]          # A^T gFa = dF/dW
    fLa = _v3[56]          # A fL, A mL (a)
    mLa = _v3[57]
    tipF = 1.0
    tip = False

    # each element's numbers are copied into these work arrays, viewed once here: a view made per
    # element costs a reference count up and down, and the 16 views an element were half of this
    # kernel's time on the BO-105/BMR blade (docs/decisions/032); a copy of the 132 numbers is cheap
    xi = np.empty((2, N_ELEMENT_UNKNOWNS))
    _m66 = np.empty((2, 6, 6))
    _e33 = np.empty((2, 3, 3))
    dmp = np.empty(6)
    u = xi[0, 0:3]
    th = xi[0, 3:6]
    Fv = xi[0, 6:9]
    Mv = xi[0, 9:12]
    Pv = xi[0, 12:15]
    Hv = xi[0, 15:18]
    ud = xi[1, 0:3]
    thd = xi[1, 3:6]
    Fd = xi[1, 6:9]
    Md = xi[1, 9:12]
    Pd = xi[1, 12:15]
    Hd = xi[1, 15:18]
    Cab = _e33[0]
    R0i = _e33[1]
    S = _m66[0]
    Ms = _m66[1]

    for i in range(n):
        for a in range(N_ELEMENT_UNKNOWNS):
            xi[0, a] = x[i, a]
            xi[1, a] = xdot[i, a]
        for a in range(3):
            for b in range(3):
                Cab[a, b] = frames[i, a, b]
                R0i[a, b] = R0[i, a, b]
        for a in range(6):
            dmp[a] = damping[i, a]
            for b in range(6):
                S[a, b] = compliance[i, a, b]
                Ms[a, b] = mass[i, a, b]
        h = half_lengths[i]
        mu = Ms[0, 0]
        damped = False
        for a in range(6):
            if dmp[a] != 0.0:
                damped = True
        if damped:
            for a in range(3):
                Ft[a] = Fv[a] + dmp[a] * Fd[a]
                Mt[a] = Mv[a] + dmp[a + 3] * Md[a]
        else:
            for a in range(3):
                Ft[a] = Fv[a]
                Mt[a] = Mv[a]

        # --- kinematics of the rotation ------------------------------------
        rotation_into(th, Rl, dRl, want_jacobian)
        _mm(R0i, Rl, Rt)
        _mm(Rt, Cab, A)
        q_inverse_into(th, Qi, dQi, want_jacobian)
        q_into(th, Q, dQ, dQi, want_jacobian)
        if want_jacobian:
            for k in range(3):
                _mm(R0i, dRl[k], tmp33)
                for a in range(3):
                    for b in range(3):
                        dRt[k, a, b] = tmp33[a, b]
                _mm(tmp33, Cab, dA[k])

        # --- strains and stress-resultant terms ------------------------------
        for a in range(3):
            gam[a] = 0.0
            kap[a] = 0.0
            for b in range(3):
                gam[a] += S[a, b] * Fv[b] + S[a, b + 3] * Mv[b]
                kap[a] += S[a + 3, b] * Fv[b] + S[a + 3, b + 3] * Mv[b]
        e1g[0] = 1.0 + gam[0]
        e1g[1] = gam[1]
        e1g[2] = gam[2]
        _mv(A, Ft, AF)
        _mv(A, Mt, AM)
        _cross(e1g, Ft, c)
        _mv(A, c, Ac)
        _mv(A, e1g, Ae)
        _mv(Cab, kap, Cabk)
        _mv(Qi, Cabk, QCk)

        # --- velocities and momentum balance terms ---------------------------
        _mv(Q, thd, w)
        for a in range(3):
            ru[a] = centres[i, a] + u[a]
        _cross(omega, ru, vv)
        for a in range(3):
            vv[a] += ud[a]
        _mtv(A, vv, V)
        _mtv(A, omega, Om)
        _mtv(Cab, w, Cw)
        for a in range(3):
            Om[a] += Cw[a]
        if want_jacobian:               # C^ab P, C^ab H: only the derivatives read them
            _mv(Cab, Pv, CP)
            _mv(Cab, Hv, CH)
        _momentum_rate(A, Rt, Cab, omega, w, Pv, Pd, GP, t1, t2)
        _momentum_rate(A, Rt, Cab, omega, w, Hv, Hd, GH, t1, t2)
        _cross(V, Pv, VxP)
        _mv(A, VxP, t4)
        for a in range(3):
            GH[a] += t4[a]
        if accelerating:
            _cross(alpha, ru, bet)
            _mtv(A, bet, dVa)
            _mtv(A, alpha, dOa)
            _mass_times(Ms, dVa, dOa, Pe, He)
            _mv(A, Pe, t1)
            _mv(A, He, t2)
            for a in range(3):
                GP[a] += t1[a]
                GH[a] += t2[a]

        # --- distributed loads -----------------------------------------------
        hl = h * load_factor
        loaded = weighty
        for a in range(3):
            if f_dead[i, a] != 0.0 or m_dead[i, a] != 0.0 or f_follower[i, a] != 0.0 or m_follower[i, a] != 0.0:
                loaded = True
        if loaded:
            _mv(A, f_follower[i], t1)
            _mv(A, m_follower[i], t2)
            _mv(A, first_mass_moment[i], Axi)
            _cross(Axi, gravity, t3)
            for a in range(3):
                fl[a] = hl * (f_dead[i, a] + mu * gravity[a] + t1[a])
                ml[a] = hl * (m_dead[i, a] + t2[a] + t3[a])
        else:                           # no load and no gravity: the sums above are zeros
            for a in range(3):
                fl[a] = 0.0
                ml[a] = 0.0

        # --- air loads (T39): follower loads from the section's motion --------
        aero_on = aero_sec[i, 0] != 0.0
        if aero_on:
            wair[0] = air_w[1]
            wair[1] = air_w[2]
            wair[2] = air_w[3] + air_dz[i]
            dch[0] = 0.0
            dch[1] = np.cos(aero_sec[i, 2])
            dch[2] = np.sin(aero_sec[i, 2])
            off = aero_sec[i, 3] - 0.5 * aero_sec[i, 1]
            for a in range(3):
                r34[a] = off * dch[a]
            _cross(Om, r34, t1)
            _mtv(A, wair, AtW)
            for a in range(3):
                Wv[a] = AtW[a] - V[a] - t1[a]
            tipF = 1.0
            tip = aero_sec[i, 11] != 0.0
            if tip:
                _mv(A, Wv, Wa)
                tipF = tip_loss_factor(Wa, centres[i], aero_sec[i, 11], aero_sec[i, 12], gFa)
            section_airloads(Wv, aero_sec[i], aero_tab, rho, tipF, fB, mB, dfW, dmW, fL, mL)
            if tip:                      # F's own dependence on W: d(F f_L)/dW += f_L (A^T dF/dWa)^T
                _mtv(A, gFa, gFB)
                for a in range(3):
                    for b in range(3):
                        dfW[a, b] += fL[a] * gFB[b]
                        dmW[a, b] += mL[a] * gFB[b]
                _mv(A, fL, fLa)
                _mv(A, mL, mLa)
            _mv(A, fB, fa)
            _mv(A, mB, ma)
            for a in range(3):
                fl[a] += h * fa[a]
                ml[a] += h * ma[a]
                aero_out[i, a] = 2.0 * h * fa[a]
                aero_out[i, 3 + a] = 2.0 * h * ma[a]

        # --- residual ----------------------------------------------------------
        for a in range(3):
            res[i, ROW_FU_S + a] = AF[a] + fl[a] - h * GP[a]
            res[i, ROW_FU_E + a] = -AF[a] + fl[a] - h * GP[a]
            res[i, ROW_FPSI_S + a] = AM[a] + ml[a] + h * Ac[a] - h * GH[a]
            res[i, ROW_FPSI_E + a] = -AM[a] + ml[a] + h * Ac[a] - h * GH[a]
            kin = h * (Ae[a] - Cab[a, 0])
            res[i, ROW_FF_S + a] = u[a] - kin
            res[i, ROW_FF_E + a] = -u[a] - kin
            res[i, ROW_FM_S + a] = th[a] - h * QCk[a]
            res[i, ROW_FM_E + a] = -th[a] - h * QCk[a]
            res[i, ROW_FP + a] = Pv[a]
            res[i, ROW_FH + a] = Hv[a]
        for a in range(3):
            for b in range(3):
                res[i, ROW_FP + a] -= Ms[a, b] * V[b] + Ms[a, b + 3] * Om[b]
                res[i, ROW_FH + a] -= Ms[a + 3, b] * V[b] + Ms[a + 3, b + 3] * Om[b]

        if not want_jacobian:
            continue

        J = jac_x[i]
        Jd = jac_xdot[i]

        # --- derivatives with respect to theta (column THETA + k) -------------
        for k in range(3):
            col = THETA + k
            # dV/dtheta_k and dOmega/dtheta_k
            for a in range(3):
                dV[a, k] = dA[k, 0, a] * vv[0] + dA[k, 1, a] * vv[1] + dA[k, 2, a] * vv[2]
            _mv(dQ[k], thd, dw)
            _mtv(Cab, dw, t1)
            for a in range(3):
                dOm[a, k] = (dA[k, 0, a] * omega[0] + dA[k, 1, a] * omega[1]
                             + dA[k, 2, a] * omega[2] + t1[a])
            # force rows: dA F, follower load, dG_P
            _mv(dA[k], Ft, t1)
            _mv(dA[k], f_follower[i], t2)
            # dG_P/dtheta_k (GP reused as scratch: the residual is written)
            _momentum_rate_dtheta(dA[k], dRt[k], Rt, omega, w, dw, CP, Pv, Pd, GP, t3, t4)
            for a in range(3):
                dfl = hl * t2[a]
                J[ROW_FU_S + a, col] = t1[a] + dfl - h * GP[a]
                J[ROW_FU_E + a, col] = -t1[a] + dfl - h * GP[a]
            # moment rows: dA M, dA c, follower, gravity, dG_H
            _mv(dA[k], Mt, t1)
            _mv(dA[k], c, t2)
            _mv(dA[k], m_follower[i], t3)
            _mv(dA[k], first_mass_moment[i], t4)
            _cross(t4, gravity, ej)
            for a in range(3):
                ml[a] = hl * (t3[a] + ej[a])   # reuse ml as d mbar
            _momentum_rate_dtheta(dA[k], dRt[k], Rt, omega, w, dw, CH, Hv, Hd, GH, t3, t4)
            _mv(dA[k], VxP, t3)
            for a in range(3):
                GH[a] += t3[a]
            for a in range(3):
                ej[a] = dV[a, k]
            _cross(ej, Pv, t4)
            _mv(A, t4, t3)
            for a in range(3):
                GH[a] += t3[a]
                J[ROW_FPSI_S + a, col] = t1[a] + ml[a] + h * t2[a] - h * GH[a]
                J[ROW_FPSI_E + a, col] = -t1[a] + ml[a] + h * t2[a] - h * GH[a]
            # compatibility rows
            _mv(dA[k], e1g, t1)
            _mv(dQi[k], Cabk, t2)
            for a in range(3):
                J[ROW_FF_S + a, col] = -h * t1[a]
                J[ROW_FF_E + a, col] = -h * t1[a]
                J[ROW_FM_S + a, col] = -h * t2[a]
                J[ROW_FM_E + a, col] = -h * t2[a]
            J[ROW_FM_S + k, col] += 1.0
            J[ROW_FM_E + k, col] -= 1.0
            # centre rows
            for a in range(3):
                acc_p = 0.0
                acc_h = 0.0
                for b in range(3):
                    acc_p += Ms[a, b] * dV[b, k] + Ms[a, b + 3] * dOm[b, k]
                    acc_h += Ms[a + 3, b] * dV[b, k] + Ms[a + 3, b + 3] * dOm[b, k]
                J[ROW_FP + a, col] = -acc_p
                J[ROW_FH + a, col] = -acc_h

        # --- derivatives with respect to u (through V only, and f_F) ----------
        for j in range(3):
            col = U + j
            J[ROW_FF_S + j, col] = 1.0
            J[ROW_FF_E + j, col] = -1.0
            for a in range(3):
                ej[a] = 0.0
            ej[j] = 1.0
            _cross(omega, ej, t1)
            _mtv(A, t1, t2)                   # dV/du_j
            for a in range(3):
                dVu[a, j] = t2[a]
            _cross(t2, Pv, t3)
            _mv(A, t3, t4)                    # dG_H/du_j
            for a in range(3):
                J[ROW_FPSI_S + a, col] = -h * t4[a]
                J[ROW_FPSI_E + a, col] = -h * t4[a]
                acc_p = 0.0
                acc_h = 0.0
                for b in range(3):
                    acc_p += Ms[a, b] * t2[b]
                    acc_h += Ms[a + 3, b] * t2[b]
                J[ROW_FP + a, col] = -acc_p
                J[ROW_FH + a, col] = -acc_h

        # --- derivatives with respect to F and M (directly and via strains) ---
        for j in range(6):
            col = F + j
            for a in range(3):
                t1[a] = S[a, j]          # d gamma / d (F, M)_j
                t2[a] = S[a + 3, j]      # d kappa / d (F, M)_j
            # d c = d gamma x F_total + e1g x dF
            _cross(t1, Ft, t3)
            if j < 3:
                for a in range(3):
                    ej[a] = 0.0
                ej[j] = 1.0
                _cross(e1g, ej, t4)
                for a in range(3):
                    t3[a] += t4[a]
            _mv(A, t3, t4)               # A dc
            _mv(A, t1, t3)               # A d gamma
            _mv(Cab, t2, ej)
            _mv(Qi, ej, t2)              # Q^-1 Cab d kappa
            for a in range(3):
                J[ROW_FPSI_S + a, col] = h * t4[a]
                J[ROW_FPSI_E + a, col] = h * t4[a]
                J[ROW_FF_S + a, col] = -h * t3[a]
                J[ROW_FF_E + a, col] = -h * t3[a]
                J[ROW_FM_S + a, col] = -h * t2[a]
                J[ROW_FM_E + a, col] = -h * t2[a]
            for a in range(3):
                if j < 3:
                    J[ROW_FU_S + a, col] = A[a, j]
                    J[ROW_FU_E + a, col] = -A[a, j]
                else:
                    J[ROW_FPSI_S + a, col] += A[a, j - 3]
                    J[ROW_FPSI_E + a, col] -= A[a, j - 3]

        # --- derivatives with respect to P and H -------------------------------
        for j in range(3):
            for a in range(3):
                ej[a] = Cab[a, j]
            _cross(w, ej, t1)
            _mv(Rt, t1, t2)                  # Rt (w x Cab e_j)
            for a in range(3):
                t3[a] = A[a, j]
            _cross(omega, t3, t1)            # omega x A e_j
            for a in range(3):
                dgp = t1[a] + t2[a]          # dG_P/dP_j = dG_H/dH_j
                J[ROW_FU_S + a, P + j] = -h * dgp
                J[ROW_FU_E + a, P + j] = -h * dgp
                J[ROW_FPSI_S + a, H + j] = -h * dgp
                J[ROW_FPSI_E + a, H + j] = -h * dgp
            # dG_H/dP_j = A (V x e_j)
            for a in range(3):
                ej[a] = 0.0
            ej[j] = 1.0
            _cross(V, ej, t1)
            _mv(A, t1, t2)
            for a in range(3):
                J[ROW_FPSI_S + a, P + j] += -h * t2[a]
                J[ROW_FPSI_E + a, P + j] += -h * t2[a]
            J[ROW_FP + j, P + j] = 1.0
            J[ROW_FH + j, H + j] = 1.0

        # --- derivatives with respect to the rates -----------------------------
        for j in range(3):
            # u_dot: V = A^T (... + u_dot)
            for a in range(3):
                t1[a] = A[j, a]              # dV/du_dot_j = A^T e_j
            _cross(t1, Pv, t2)
            _mv(A, t2, t3)
            for a in range(3):
                Jd[ROW_FPSI_S + a, U + j] = -h * t3[a]
                Jd[ROW_FPSI_E + a, U + j] = -h * t3[a]
                acc_p = 0.0
                acc_h = 0.0
                for b in range(3):
                    acc_p += Ms[a, b] * t1[b]
                    acc_h += Ms[a + 3, b] * t1[b]
                Jd[ROW_FP + a, U + j] = -acc_p
                Jd[ROW_FH + a, U + j] = -acc_h
            # theta_dot: w = Q theta_dot
            for a in range(3):
                dw[a] = Q[a, j]
            _cross(dw, CP, t1)
            _mv(Rt, t1, t2)
            _cross(dw, CH, t1)
            _mv(Rt, t1, t3)
            _mtv(Cab, dw, t4)                # dOmega/dtheta_dot_j
            for a in range(3):
                Jd[ROW_FU_S + a, THETA + j] = -h * t2[a]
                Jd[ROW_FU_E + a, THETA + j] = -h * t2[a]
                Jd[ROW_FPSI_S + a, THETA + j] = -h * t3[a]
                Jd[ROW_FPSI_E + a, THETA + j] = -h * t3[a]
                acc_p = 0.0
                acc_h = 0.0
                for b in range(3):
                    acc_p += Ms[a, b + 3] * t4[b]
                    acc_h += Ms[a + 3, b + 3] * t4[b]
                Jd[ROW_FP + a, THETA + j] = -acc_p
                Jd[ROW_FH + a, THETA + j] = -acc_h
            # P_dot, H_dot
            for a in range(3):
                Jd[ROW_FU_S + a, P + j] = -h * A[a, j]
                Jd[ROW_FU_E + a, P + j] = -h * A[a, j]
                Jd[ROW_FPSI_S + a, H + j] = -h * A[a, j]
                Jd[ROW_FPSI_E + a, H + j] = -h * A[a, j]

        # --- structural damping: rates of F and M (T32) --------------------------
        if damped:
            for j in range(3):
                for a in range(3):
                    ej[a] = 0.0
                ej[j] = 1.0
                _cross(e1g, ej, t1)
                _mv(A, t1, t2)               # A (e1 + gamma) x e_j
                mf = dmp[j]
                mm_ = dmp[j + 3]
                for a in range(3):
                    Jd[ROW_FU_S + a, F + j] = mf * A[a, j]
                    Jd[ROW_FU_E + a, F + j] = -mf * A[a, j]
                    Jd[ROW_FPSI_S + a, F + j] = h * mf * t2[a]
                    Jd[ROW_FPSI_E + a, F + j] = h * mf * t2[a]
                    Jd[ROW_FPSI_S + a, M + j] = mm_ * A[a, j]
                    Jd[ROW_FPSI_E + a, M + j] = -mm_ * A[a, j]

        # --- explicit frame angular acceleration (hub motion, steady) ----------
        if accelerating:
            for k in range(3):
                col = THETA + k
                for a in range(3):
                    t1[a] = dA[k, 0, a] * bet[0] + dA[k, 1, a] * bet[1] + dA[k, 2, a] * bet[2]
                    t2[a] = dA[k, 0, a] * alpha[0] + dA[k, 1, a] * alpha[1] + dA[k, 2, a] * alpha[2]
                _mass_times(Ms, t1, t2, t3, t4)
                _mv(A, t3, t1)
                _mv(dA[k], Pe, t2)
                _mv(A, t4, ej)
                _mv(dA[k], He, dw)
                for a in range(3):
                    J[ROW_FU_S + a, col] -= h * (t1[a] + t2[a])
                    J[ROW_FU_E + a, col] -= h * (t1[a] + t2[a])
                    J[ROW_FPSI_S + a, col] -= h * (ej[a] + dw[a])
                    J[ROW_FPSI_E + a, col] -= h * (ej[a] + dw[a])
            for j in range(3):
                col = U + j
                for a in range(3):
                    ej[a] = 0.0
                ej[j] = 1.0
                _cross(alpha, ej, t1)
                _mtv(A, t1, t2)                  # d(A^T beta)/du_j
                _mass_times(Ms, t2, zero3, t3, t4)
                _mv(A, t3, t1)
                _mv(A, t4, ej)
                for a in range(3):
                    J[ROW_FU_S + a, col] -= h * t1[a]
                    J[ROW_FU_E + a, col] -= h * t1[a]
                    J[ROW_FPSI_S + a, col] -= h * ej[a]
                    J[ROW_FPSI_E + a, col] -= h * ej[a]


        # --- air loads (T37): W = A^T w - V - Omega x r_34 through A, V, Omega --
        if aero_on:
            for cc in range(13):
                # dW/d(column cc): theta_k (0..2), u_j (3..5), u_dot_j (6..8), theta_dot_j (9..11), w_z (12)
                if cc < 3:
                    for a in range(3):
                        s5[a] = dOm[a, cc]
                    _cross(s5, r34, s6)
                    for a in range(3):
                        dWv[a] = (dA[cc, 0, a] * wair[0] + dA[cc, 1, a] * wair[1] + dA[cc, 2, a] * wair[2]
                                  - dV[a, cc] - s6[a])
                elif cc < 6:
                    for a in range(3):
                        dWv[a] = -dVu[a, cc - 3]
                elif cc < 9:
                    for a in range(3):
                        dWv[a] = -A[cc - 6, a]
                elif cc < 12:
                    for a in range(3):
                        s6[a] = Q[a, cc - 9]
                    _mtv(Cab, s6, s5)            # dOmega/dtheta_dot_j
                    _cross(s5, r34, s6)
                    for a in range(3):
                        dWv[a] = -s6[a]
                else:
                    for a in range(3):
                        dWv[a] = A[2, a]
                _mv(dfW, dWv, s5)
                _mv(A, s5, dfa)
                _mv(dmW, dWv, s5)
                _mv(A, s5, dma)
                if cc < 3:
                    _mv(dA[cc], fB, s5)
                    _mv(dA[cc], mB, s6)
                    for a in range(3):
                        dfa[a] += s5[a]
                        dma[a] += s6[a]
                    if tip:              # and through A at fixed W: dWa = dA W
                        _mv(dA[cc], Wv, s5)
                        g = gFa[0] * s5[0] + gFa[1] * s5[1] + gFa[2] * s5[2]
                        for a in range(3):
                            dfa[a] += fLa[a] * g
                            dma[a] += mLa[a] * g
                aero_out[i, 6 + cc] = 2.0 * h * dfa[2]
                if cc == 12:
                    for a in range(3):
                        aero_out[i, 19 + a] = h * dfa[a]
                        aero_out[i, 22 + a] = h * dma[a]
                    continue
                Jt = J if cc < 6 else Jd
                col = THETA + cc if cc < 3 else (U + cc - 3 if cc < 6 else (U + cc - 6 if cc < 9 else THETA + cc - 9))
                for a in range(3):
                    Jt[ROW_FU_S + a, col] += h * dfa[a]
                    Jt[ROW_FU_E + a, col] += h * dfa[a]
                    Jt[ROW_FPSI_S + a, col] += h * dma[a]
                    Jt[ROW_FPSI_E + a, col] += h * dma[a]


def jacobian_pattern(frame_acceleration: bool = False, aerodynamic: bool = False) -> np.ndarray:
    """Structural non-zeros (30, 18) of ``d res/d x`` union ``d res/d xdot``.

    Derived from the equations above (which unknowns each row can depend on);
    the tests check that the kernel's Jacobian vanishes outside it.  The
    force rows depend on ``u`` only through an explicit frame angular
    acceleration ``alpha`` (hub motion in a steady analysis): with
    ``frame_acceleration`` False that block is left out, so that models
    without it keep the pattern (and the factorisations) they had.  Air
    loads (``aerodynamic``) make the force rows depend on ``u`` and ``u_dot``
    too (through the section velocity).
    """
    pat = np.zeros((N_ELEMENT_ROWS, N_ELEMENT_UNKNOWNS), dtype=bool)
    blk = {"u": U, "theta": THETA, "F": F, "M": M, "P": P, "H": H}
    deps = {
        (ROW_FU_S, ROW_FU_E): (("u", "theta", "F", "P") if frame_acceleration or aerodynamic
                               else ("theta", "F", "P")),
        (ROW_FPSI_S, ROW_FPSI_E): ("u", "theta", "F", "M", "P", "H"),
        (ROW_FF_S, ROW_FF_E): ("u", "theta", "F", "M"),
        (ROW_FM_S, ROW_FM_E): ("theta", "F", "M"),
        (ROW_FP, ROW_FH): ("u", "theta", "P", "H"),
    }
    for rows, names in deps.items():
        for r in rows:
            for name in names:
                c = blk[name]
                pat[r:r + 3, c:c + 3] = True
    return pat
