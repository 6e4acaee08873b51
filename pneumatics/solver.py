"""Compiled pneumatic network solver (numba nopython): the per-step kernel the vehicle callback calls.

The network is a set of capacitive nodes (airsprings, pipe volumes, tees) with states m (kg) and U = m cv T (J),
joined by resistive branches (pipes, orifices, check valves, leveling-valve fill/exhaust orifices, leaks, mass
sources) and bounded by ideal boundary nodes (tanks, atmosphere) of fixed p and T. Node equations (seed eq. 1-15,
37-40 in conservative form, see airspring.py):

    dm_i/dt = sum_k mdot_k,in
    dU_i/dt = sum_k mdot_k,in cp T_upstream,k - p_i dV_i/dt + kS_i (T_ext - T_i)

Time integration: variable-step BDF2 (second order, L-stable enough for the stiff pipe nodes whose time constants
are ~30 us against a 1 ms step), started and restarted with one backward-Euler step after any leveling-valve
event (a fill or exhaust area switching between zero and non-zero) and after step-ratio jumps beyond the BDF2
zero-stability limit (1 + sqrt 2). Each independent sub-network (connected component of the internal nodes; the
ideal tanks and the atmosphere separate them) is solved by its own simplified Newton iteration on a small dense
system, scaled by the state magnitudes. The Jacobian (branch derivatives by one-sided differences, node terms
analytic) is LU-factored and kept while the step size holds and convergence stays fast. If Newton fails the whole
step is retried with 2, 4, ... 64 substeps. A step that cannot be completed, produces a non-finite or non-positive
state, or sees an airspring height outside its polynomials with no end stop, returns a non-zero status and leaves
the state at the start of the step.

Because the branch flows enter the node equations antisymmetrically, the total mass of a closed network is
conserved by the discrete scheme to round-off.

All data lives in four flat float/int arrays (ip, fp, st, wk); `unpack` turns them into a namedtuple of views, so
the vehicle's native MuJoCo callback needs only four pointers. st holds everything that influences the future
(states, history, spool states, factored Jacobians), so copying st is a complete checkpoint.
"""
import math
from collections import namedtuple

import numba as nb
import numpy as np

from .airspring import NCOEF, area, dvolume_dh, end_stop_force, volume
from .check_valve import opening_fraction
from .gas import viscosity
from .leveling_valve import table_lookup
from .orifice import CQ_PERRY, orifice_mdot
from .pipe import pipe_mdot

# branch kinds
BR_ORIFICE = 0
BR_CHECK = 1
BR_PIPE = 2
BR_FILL = 3
BR_EXHAUST = 4
BR_SOURCE = 5

# step status codes
OK = 0
ERR_NEWTON = 1
ERR_NONFINITE = 2
ERR_HEIGHT = 3
STATUS_TEXT = {
    OK: "ok",
    ERR_NEWTON: "pneumatic Newton iteration did not converge even with 64 substeps",
    ERR_NONFINITE: "pneumatic state became non-finite or non-positive (mass, energy or pressure <= 0)",
    ERR_HEIGHT: "airspring height outside its A_e/V polynomial range with no end stop holding it",
}

# (name, store): store is the flat array a field lives in
FIELDS = (
    ("sizes", "i"), ("node_spring", "i"), ("node_comp", "i"), ("node_local", "i"),
    ("br_kind", "i"), ("br_a", "i"), ("br_b", "i"), ("br_mode", "i"), ("br_valve", "i"), ("br_src", "i"),
    ("spr_node", "i"), ("spr_hold", "i"),
    ("vlv_tab_off", "i"), ("vlv_tab_n", "i"), ("vlv_blocked", "i"),
    ("comp_node_ptr", "i"), ("comp_nodes", "i"), ("comp_br_ptr", "i"), ("comp_brs", "i"), ("comp_lu_ptr", "i"),
    ("gas", "f"), ("node_V0", "f"), ("node_kS", "f"),
    ("br_area", "f"), ("br_coef", "f"), ("br_reg", "f"), ("br_D", "f"), ("br_L", "f"), ("br_rr", "f"),
    ("br_crack", "f"), ("br_open", "f"), ("br_tc", "f"),
    ("spr_coef", "f"), ("spr_lim", "f"), ("vlv_par", "f"), ("vlv_tab", "f"),
    ("clock", "s"), ("m", "s"), ("U", "s"), ("m1", "s"), ("U1", "s"), ("bnd_p", "s"), ("bnd_T", "s"),
    ("src_mdot", "s"), ("h_in", "s"), ("hd_in", "s"), ("x_in", "s"), ("spool", "s"), ("vlv_state", "s"),
    ("br_mdot", "s"), ("br_cum", "s"), ("jac_c", "s"), ("lu", "s"), ("piv", "s"),
    ("node_p", "w"), ("node_T", "w"), ("node_V", "w"), ("node_dV", "w"), ("br_aeff", "w"),
    ("x", "w"), ("xn", "w"), ("cvec", "w"), ("xref", "w"), ("res", "w"), ("dx", "w"), ("dfl", "w"),
    ("sub_h", "w"), ("sub_hd", "w"), ("sub_x", "w"), ("backup", "w"), ("stp", "w"),
    ("vol", "s"), ("vol1", "s"),
)
FIELD_NAMES = tuple(f for f, _ in FIELDS)
Net = namedtuple("Net", FIELD_NAMES)

# sizes[] slots
S_NODES, S_BND, S_BR, S_SPR, S_VLV, S_COMP, S_SRC = range(7)
# gas[] slots
G_R, G_GAMMA, G_PATM, G_TEXT, G_CP, G_CV, G_TOL = range(7)
# clock[] slots
C_T, C_DTLAST, C_HIST, C_STEPS, C_STATUS, C_NEWTON, C_JAC, C_SUBSTEPS = range(8)
N_CLOCK = 8
# spr_lim[] per spring
L_HMIN, L_HMAX, L_BUMP, L_REB, L_K, L_C = range(6)
N_LIM = 6
# vlv_par[] per valve
V_OMEGA, V_ZETA, V_GAIN, V_OFFSET = range(4)
N_VPAR = 4
N_TC = 6

MAX_SUBSTEP_LEVEL = 6      # up to 2^6 = 64 substeps
MAX_NEWTON = 8
BDF2_MAX_RATIO = 2.4       # < 1 + sqrt(2), the variable-step BDF2 zero-stability limit


@nb.njit(cache=True, inline="always")
def _seg(ip, arr, slot):
    o = ip[2 * slot]
    return arr[o:o + ip[2 * slot + 1]]


@nb.njit(cache=True)
def unpack(ip, fp, st, wk):
    """Views into the flat arrays, in FIELDS order (header: ip[2 k], ip[2 k + 1] = offset, length of field k)."""
    return Net(
        _seg(ip, ip, 0), _seg(ip, ip, 1), _seg(ip, ip, 2), _seg(ip, ip, 3),
        _seg(ip, ip, 4), _seg(ip, ip, 5), _seg(ip, ip, 6), _seg(ip, ip, 7), _seg(ip, ip, 8), _seg(ip, ip, 9),
        _seg(ip, ip, 10), _seg(ip, ip, 11),
        _seg(ip, ip, 12), _seg(ip, ip, 13), _seg(ip, ip, 14),
        _seg(ip, ip, 15), _seg(ip, ip, 16), _seg(ip, ip, 17), _seg(ip, ip, 18), _seg(ip, ip, 19),
        _seg(ip, fp, 20), _seg(ip, fp, 21), _seg(ip, fp, 22),
        _seg(ip, fp, 23), _seg(ip, fp, 24), _seg(ip, fp, 25), _seg(ip, fp, 26), _seg(ip, fp, 27), _seg(ip, fp, 28),
        _seg(ip, fp, 29), _seg(ip, fp, 30), _seg(ip, fp, 31),
        _seg(ip, fp, 32), _seg(ip, fp, 33), _seg(ip, fp, 34), _seg(ip, fp, 35),
        _seg(ip, st, 36), _seg(ip, st, 37), _seg(ip, st, 38), _seg(ip, st, 39), _seg(ip, st, 40),
        _seg(ip, st, 41), _seg(ip, st, 42),
        _seg(ip, st, 43), _seg(ip, st, 44), _seg(ip, st, 45), _seg(ip, st, 46), _seg(ip, st, 47),
        _seg(ip, st, 48),
        _seg(ip, st, 49), _seg(ip, st, 50), _seg(ip, st, 51), _seg(ip, st, 52), _seg(ip, st, 53),
        _seg(ip, wk, 54), _seg(ip, wk, 55), _seg(ip, wk, 56), _seg(ip, wk, 57), _seg(ip, wk, 58),
        _seg(ip, wk, 59), _seg(ip, wk, 60), _seg(ip, wk, 61), _seg(ip, wk, 62), _seg(ip, wk, 63),
        _seg(ip, wk, 64), _seg(ip, wk, 65),
        _seg(ip, wk, 66), _seg(ip, wk, 67), _seg(ip, wk, 68), _seg(ip, wk, 69), _seg(ip, wk, 70),
        _seg(ip, st, 71), _seg(ip, st, 72),
    )


# ----------------------------------------------------------------------------------------------- branch physics
@nb.njit(cache=True)
def branch_mdot(v, k, pa, Ta, pb, Tb):
    """Mass flow a -> b of branch k (kg/s) at end states (pa, Ta), (pb, Tb); areas from v.br_aeff."""
    kind = v.br_kind[k]
    R = v.gas[G_R]
    gamma = v.gas[G_GAMMA]
    if kind == BR_PIPE:
        return pipe_mdot(v.br_D[k], v.br_L[k], v.br_rr[k], v.br_tc[N_TC * k:N_TC * (k + 1)], pa, Ta, pb, Tb, R,
                         viscosity(0.5 * (Ta + Tb)))
    if kind == BR_SOURCE:
        return v.src_mdot[v.br_src[k]]
    a = v.br_aeff[k]
    if kind == BR_CHECK:
        a *= opening_fraction(pa - pb, v.br_crack[k], v.br_open[k])
    if a <= 0.0:
        return 0.0
    return orifice_mdot(v.br_mode[k], a, v.br_coef[k], pa, Ta, pb, Tb, gamma, R, v.br_reg[k])


@nb.njit(cache=True, inline="always")
def _node_pT(v, n):
    nn = v.sizes[S_NODES]
    if n >= nn:
        return v.bnd_p[n - nn], v.bnd_T[n - nn]
    return v.node_p[n], v.node_T[n]


@nb.njit(cache=True)
def update_areas(v):
    """Effective areas of all branches at the current spool positions; returns True if a valve event occurred."""
    event = False
    for k in range(v.sizes[S_BR]):
        kind = v.br_kind[k]
        if kind == BR_FILL or kind == BR_EXHAUST:
            j = v.br_valve[k]
            a = 0.0
            if v.vlv_blocked[j] == 0:
                o = v.vlv_tab_off[j]
                n = v.vlv_tab_n[j]
                tab = v.vlv_tab[o:o + 3 * n].reshape((3, n))
                a = table_lookup(tab, 1 if kind == BR_FILL else 2, v.spool[4 * j])
            slot = 2 * j + (0 if kind == BR_FILL else 1)
            active = 1.0 if a > 0.0 else 0.0
            if active != v.vlv_state[slot]:
                event = True
                v.vlv_state[slot] = active
            v.br_aeff[k] = a
        elif kind == BR_ORIFICE or kind == BR_CHECK:
            v.br_aeff[k] = v.br_area[k]
    return event


# ------------------------------------------------------------------------------------------------ node geometry
@nb.njit(cache=True)
def update_geometry(v, heights, rates):
    """Node volumes and dV/dt from the airspring heights; returns False if a height is outside an unheld range."""
    for n in range(v.sizes[S_NODES]):
        v.node_V[n] = v.node_V0[n]
        v.node_dV[n] = 0.0
    for s in range(v.sizes[S_SPR]):
        lim = v.spr_lim[N_LIM * s:N_LIM * (s + 1)]
        c = v.spr_coef[2 * NCOEF * s:2 * NCOEF * (s + 1)].reshape((2, NCOEF))
        h = heights[s]
        if not (h >= lim[L_HMIN] and h <= lim[L_HMAX]):
            hold = v.spr_hold[s]
            if h < lim[L_HMIN] and (hold & 1):
                h = lim[L_HMIN]
            elif h > lim[L_HMAX] and (hold & 2):
                h = lim[L_HMAX]
            else:
                return False
            dv = 0.0
        else:
            dv = dvolume_dh(c, h) * rates[s]
        n = v.spr_node[s]
        v.node_V[n] += volume(c, h)
        v.node_dV[n] += dv
    return True


@nb.njit(cache=True)
def spring_forces(v, heights, rates, forces):
    """Airspring forces (N), eq. 16: (p - p_atm) A_e(h) + end-stop force, from the current node pressures."""
    patm = v.gas[G_PATM]
    for s in range(v.sizes[S_SPR]):
        lim = v.spr_lim[N_LIM * s:N_LIM * (s + 1)]
        c = v.spr_coef[2 * NCOEF * s:2 * NCOEF * (s + 1)].reshape((2, NCOEF))
        h = min(max(heights[s], lim[L_HMIN]), lim[L_HMAX])
        n = v.spr_node[s]
        p = (v.gas[G_GAMMA] - 1.0) * v.U[n] / v.node_V[n]
        forces[s] = (p - patm) * area(c, h) + end_stop_force(heights[s], rates[s], lim[L_BUMP], lim[L_REB],
                                                             lim[L_K], lim[L_C])


# ---------------------------------------------------------------------------------------------- dense algebra
@nb.njit(cache=True)
def lu_factor(a, piv, n):
    """In-place LU with partial pivoting of the n x n row-major matrix a; piv stores row swaps as floats."""
    for k in range(n):
        p = k
        big = abs(a[k * n + k])
        for i in range(k + 1, n):
            t = abs(a[i * n + k])
            if t > big:
                big = t
                p = i
        piv[k] = p
        if big == 0.0:
            return False
        if p != k:
            for j in range(n):
                t = a[k * n + j]
                a[k * n + j] = a[p * n + j]
                a[p * n + j] = t
        inv = 1.0 / a[k * n + k]
        for i in range(k + 1, n):
            f = a[i * n + k] * inv
            a[i * n + k] = f
            if f != 0.0:
                for j in range(k + 1, n):
                    a[i * n + j] -= f * a[k * n + j]
    return True


@nb.njit(cache=True)
def lu_solve(a, piv, n, b):
    for k in range(n):
        p = int(piv[k])
        if p != k:
            t = b[k]
            b[k] = b[p]
            b[p] = t
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= a[i * n + j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= a[i * n + j] * b[j]
        b[i] = s / a[i * n + i]


# ------------------------------------------------------------------------------------- component equations
@nb.njit(cache=True)
def _load_state(v, c, x):
    """Node p, T of component c from the unknown vector x = (m_0, U_0, m_1, U_1, ...); False if non-physical."""
    gm1 = v.gas[G_GAMMA] - 1.0
    cv = v.gas[G_CV]
    for i in range(v.comp_node_ptr[c], v.comp_node_ptr[c + 1]):
        n = v.comp_nodes[i]
        j = 2 * (i - v.comp_node_ptr[c])
        m = x[j]
        U = x[j + 1]
        if not (m > 0.0 and U > 0.0):
            return False
        v.node_p[n] = gm1 * U / v.node_V[n]
        v.node_T[n] = U / (cv * m)
    return True


@nb.njit(cache=True)
def component_rhs(v, c, x, f):
    """f = dx/dt of component c at x (node equations in the module docstring). False if x is non-physical."""
    if not _load_state(v, c, x):
        return False
    cp = v.gas[G_CP]
    Text = v.gas[G_TEXT]
    n0 = v.comp_node_ptr[c]
    for i in range(n0, v.comp_node_ptr[c + 1]):
        n = v.comp_nodes[i]
        j = 2 * (i - n0)
        f[j] = 0.0
        f[j + 1] = -v.node_p[n] * v.node_dV[n] + v.node_kS[n] * (Text - v.node_T[n])
    for q in range(v.comp_br_ptr[c], v.comp_br_ptr[c + 1]):
        k = v.comp_brs[q]
        a = v.br_a[k]
        b = v.br_b[k]
        pa, Ta = _node_pT(v, a)
        pb, Tb = _node_pT(v, b)
        md = branch_mdot(v, k, pa, Ta, pb, Tb)
        v.dfl[k] = md
        hd = md * cp * (Ta if md >= 0.0 else Tb)
        if a < v.sizes[S_NODES]:
            j = 2 * v.node_local[a]
            f[j] -= md
            f[j + 1] -= hd
        if b < v.sizes[S_NODES]:
            j = 2 * v.node_local[b]
            f[j] += md
            f[j + 1] += hd
    return True


@nb.njit(cache=True)
def _build_jacobian(v, c, x, bh, jac, anticipate):
    """jac = I - bh df/dx (scaled by xref: rows / xref_i, columns * xref_j) for component c at x.

    anticipate: take the pressure slope of closed check valves at their fully open edge (see below)."""
    nu = 2 * (v.comp_node_ptr[c + 1] - v.comp_node_ptr[c])
    gm1 = v.gas[G_GAMMA] - 1.0
    cv = v.gas[G_CV]
    cp = v.gas[G_CP]
    nn = v.sizes[S_NODES]
    xref = v.xref
    for i in range(nu * nu):
        jac[i] = 0.0
    _load_state(v, c, x)
    n0 = v.comp_node_ptr[c]
    for i in range(n0, v.comp_node_ptr[c + 1]):
        n = v.comp_nodes[i]
        j = 2 * (i - n0)
        m = x[j]
        kS = v.node_kS[n]
        # d(-p dV + kS (Text - T))/dU and /dm
        jac[(j + 1) * nu + j + 1] -= bh * (-gm1 / v.node_V[n] * v.node_dV[n] - kS / (cv * m))
        jac[(j + 1) * nu + j] -= bh * (kS * v.node_T[n] / m)
    for q in range(v.comp_br_ptr[c], v.comp_br_ptr[c + 1]):
        k = v.comp_brs[q]
        a = v.br_a[k]
        b = v.br_b[k]
        pa, Ta = _node_pT(v, a)
        pb, Tb = _node_pT(v, b)
        md0 = branch_mdot(v, k, pa, Ta, pb, Tb)
        hd0 = md0 * cp * (Ta if md0 >= 0.0 else Tb)
        # pressures at which the pressure derivatives are taken: a closed check valve has zero slope, which hides
        # from Newton that it can open; when a Newton iteration struggles its slope is taken at the fully open edge
        # instead (an approximation of the Jacobian only -- the residual is exact; used only on refreshes, so an
        # untroubled step keeps the exact Jacobian and with it exact mass conservation of closed networks)
        qa = pa
        qb = pb
        if anticipate and v.br_kind[k] == BR_CHECK and md0 == 0.0:
            qa = pb + v.br_crack[k] + v.br_open[k]
            qb = pa - v.br_crack[k] - v.br_open[k]
        for end in range(2):
            e = a if end == 0 else b
            if e >= nn:
                continue
            je = 2 * v.node_local[e]
            dp = 1e-7 * (pa if end == 0 else pb)
            dT = 1e-7 * (Ta if end == 0 else Tb)
            if end == 0:
                m0 = branch_mdot(v, k, qa, Ta, pb, Tb)
                mp = branch_mdot(v, k, qa + dp, Ta, pb, Tb)
                mt = branch_mdot(v, k, pa, Ta + dT, pb, Tb)
                ht = mt * cp * (Ta + dT if mt >= 0.0 else Tb)
            else:
                m0 = branch_mdot(v, k, pa, Ta, qb, Tb)
                mp = branch_mdot(v, k, pa, Ta, qb + dp, Tb)
                mt = branch_mdot(v, k, pa, Ta, pb, Tb + dT)
                ht = mt * cp * (Ta if mt >= 0.0 else Tb + dT)
            Tup = Ta if m0 >= 0.0 else Tb
            dmdp = (mp - m0) / dp
            dhdp = cp * Tup * dmdp
            dmdT = (mt - md0) / dT
            dhdT = (ht - hd0) / dT
            me = x[je]
            Te = Ta if end == 0 else Tb
            Ve = v.node_V[e]
            # chain rule: p = (gamma-1) U / V, T = U / (cv m)
            dm_dm = dmdT * (-Te / me)
            dm_dU = dmdp * gm1 / Ve + dmdT / (cv * me)
            dh_dm = dhdT * (-Te / me)
            dh_dU = dhdp * gm1 / Ve + dhdT / (cv * me)
            for side in range(2):
                node = a if side == 0 else b
                if node >= nn:
                    continue
                jr = 2 * v.node_local[node]
                sgn = -1.0 if side == 0 else 1.0
                jac[jr * nu + je] -= bh * sgn * dm_dm
                jac[jr * nu + je + 1] -= bh * sgn * dm_dU
                jac[(jr + 1) * nu + je] -= bh * sgn * dh_dm
                jac[(jr + 1) * nu + je + 1] -= bh * sgn * dh_dU
    for i in range(nu):
        jac[i * nu + i] += 1.0
    for i in range(nu):
        for j in range(nu):
            jac[i * nu + j] *= xref[j] / xref[i]


@nb.njit(cache=True)
def _residual(v, c, x, nu, bh, r):
    """Scaled BDF residual r = (x - cvec - bh f(x)) / xref; returns its 2-norm (inf if x is non-physical)."""
    f = v.res
    if not component_rhs(v, c, x, f):
        return np.inf
    nrm = 0.0
    for i in range(nu):
        r[i] = (x[i] - v.cvec[i] - bh * f[i]) / v.xref[i]
        nrm += r[i] * r[i]
    return math.sqrt(nrm) if nrm < np.inf else np.inf


@nb.njit(cache=True)
def _refactor(v, c, x, nu, bh, lu, piv, anticipate):
    v.clock[C_JAC] += 1.0
    _build_jacobian(v, c, x, bh, lu, anticipate)
    ok = lu_factor(lu, piv, nu)
    v.jac_c[c] = bh if ok else 0.0
    return ok


@nb.njit(cache=True)
def _solve_component(v, c, bh, hist2, omega):
    """One implicit step of component c (v.cvec holds the BDF history term); True on convergence.

    Simplified Newton with backtracking: the stored LU is reused while it gives full steps; when a step must be
    damped, is rejected, or convergence is slow, the Jacobian is rebuilt at the current iterate. Convergence is
    declared only after a full (undamped) step with scaled residual below tol, which keeps closed-network mass
    exact (a full Newton step zeroes the residual's mass sum, whatever the Jacobian's accuracy)."""
    n0 = v.comp_node_ptr[c]
    nu = 2 * (v.comp_node_ptr[c + 1] - n0)
    x = v.x
    r = v.dx
    stp = v.stp
    xt = v.xn
    tol = v.gas[G_TOL]
    lo = v.comp_lu_ptr[c]
    lu = v.lu[lo:lo + nu * nu]
    piv = v.piv[2 * n0:2 * n0 + nu]
    for i in range(n0, v.comp_node_ptr[c + 1]):
        # predictor: densities m/V and U/V (i.e. pressures) extrapolated linearly (held after a restart), times
        # the new volume -- keeps the small pressure differences across pipes, where the flow law is steepest
        nd = v.comp_nodes[i]
        j = 2 * (i - n0)
        rho = v.m[nd] / v.vol[nd]
        e = v.U[nd] / v.vol[nd]
        if hist2:
            rho += omega * (rho - v.m1[nd] / v.vol1[nd])
            e += omega * (e - v.U1[nd] / v.vol1[nd])
            if rho <= 0.0 or e <= 0.0:
                rho = v.m[nd] / v.vol[nd]
                e = v.U[nd] / v.vol[nd]
        x[j] = rho * v.node_V[nd]
        x[j + 1] = e * v.node_V[nd]
        v.xref[j] = v.m[nd]
        v.xref[j + 1] = v.U[nd]
    fresh = False        # True while the factored Jacobian was built at the current iterate
    if v.jac_c[c] != bh:
        if not _refactor(v, c, x, nu, bh, lu, piv, False):
            return False
        fresh = True
    refreshes = 0
    nrm = _residual(v, c, x, nu, bh, r)
    for it in range(4 * MAX_NEWTON):
        v.clock[C_NEWTON] += 1.0
        for i in range(nu):
            stp[i] = -r[i]
        lu_solve(lu, piv, nu, stp)
        for i in range(nu):
            xt[i] = x[i]
        lam = 1.0
        accepted = False
        trial = np.inf
        for ls in range(10):
            for i in range(nu):
                x[i] = xt[i] + lam * stp[i] * v.xref[i]
            trial = _residual(v, c, x, nu, bh, r)
            if trial < nrm * (1.0 - 1e-4 * lam) or trial < 0.1 * tol:
                accepted = True
                break
            lam *= 0.5
        if not accepted:
            for i in range(nu):
                x[i] = xt[i]
            if fresh:
                return False
        else:
            slow = trial > 0.25 * nrm
            nrm = trial
            if lam == 1.0 and nrm < tol:
                return True
            fresh = False
            if not (lam < 1.0 or slow):
                continue
        if refreshes >= MAX_NEWTON:
            return False
        refreshes += 1     # damped, rejected or slow: rebuild the Jacobian at the current iterate
        if not _refactor(v, c, x, nu, bh, lu, piv, True):
            return False
        fresh = True
        nrm = _residual(v, c, x, nu, bh, r)
    return False


@nb.njit(cache=True)
def _advance_spools(v, h, a1, a2, bh, xin):
    """Spool second-order lag (eq. 47) by the same BDF formula (exact 2x2 solve of the linear system)."""
    for j in range(v.sizes[S_VLV]):
        sp = v.spool[4 * j:4 * j + 4]
        w = v.vlv_par[N_VPAR * j + V_OMEGA]
        z = v.vlv_par[N_VPAR * j + V_ZETA]
        k = v.vlv_par[N_VPAR * j + V_GAIN]
        u = xin[j] + v.vlv_par[N_VPAR * j + V_OFFSET]
        cy = a1 * sp[0] + a2 * sp[2]
        cvv = a1 * sp[1] + a2 * sp[3]
        det = 1.0 + 2.0 * z * w * bh + bh * bh * w * w
        vel = (cvv + bh * k * w * w * u - bh * w * w * cy) / det
        sp[2] = sp[0]
        sp[3] = sp[1]
        sp[0] = cy + bh * vel
        sp[1] = vel


@nb.njit(cache=True)
def _substep(v, h, force_restart):
    """Advance all components by h with inputs v.sub_h, v.sub_hd, v.sub_x. Returns a status code."""
    hist = v.clock[C_HIST] > 0.0 and not force_restart
    omega = h / v.clock[C_DTLAST] if hist else 0.0
    if omega > BDF2_MAX_RATIO:
        hist = False
    if hist:
        a1 = (1.0 + omega) ** 2 / (1.0 + 2.0 * omega)
        a2 = -omega * omega / (1.0 + 2.0 * omega)
        b = (1.0 + omega) / (1.0 + 2.0 * omega)
    else:
        a1 = 1.0
        a2 = 0.0
        b = 1.0
    bh = b * h
    _advance_spools(v, h, a1, a2, bh, v.sub_x)
    if update_areas(v) and hist:   # valve event: restart with backward Euler (spools stay on BDF2: smooth)
        hist = False
        a1 = 1.0
        a2 = 0.0
        bh = h
    if not update_geometry(v, v.sub_h, v.sub_hd):
        return ERR_HEIGHT
    nn = v.sizes[S_NODES]
    for c in range(v.sizes[S_COMP]):
        n0 = v.comp_node_ptr[c]
        for i in range(n0, v.comp_node_ptr[c + 1]):
            nd = v.comp_nodes[i]
            j = 2 * (i - n0)
            v.cvec[j] = a1 * v.m[nd] + a2 * v.m1[nd]
            v.cvec[j + 1] = a1 * v.U[nd] + a2 * v.U1[nd]
        if not _solve_component(v, c, bh, hist, omega):
            return ERR_NEWTON
        for i in range(n0, v.comp_node_ptr[c + 1]):
            nd = v.comp_nodes[i]
            j = 2 * (i - n0)
            if not (v.x[j] > 0.0 and v.x[j + 1] > 0.0 and v.x[j] < 1e300 and v.x[j + 1] < 1e300):
                return ERR_NONFINITE
            v.m1[nd] = v.m[nd]
            v.U1[nd] = v.U[nd]
            v.vol1[nd] = v.vol[nd]
            v.m[nd] = v.x[j]
            v.U[nd] = v.x[j + 1]
            v.vol[nd] = v.node_V[nd]
        for q in range(v.comp_br_ptr[c], v.comp_br_ptr[c + 1]):
            k = v.comp_brs[q]
            v.br_mdot[k] = v.dfl[k]
            v.br_cum[k] += h * v.dfl[k]
    for k in range(v.sizes[S_BR]):   # branches between two boundary nodes belong to no component
        a = v.br_a[k]
        b = v.br_b[k]
        if a >= nn and b >= nn:
            md = branch_mdot(v, k, v.bnd_p[a - nn], v.bnd_T[a - nn], v.bnd_p[b - nn], v.bnd_T[b - nn])
            v.br_mdot[k] = md
            v.br_cum[k] += h * md
    v.clock[C_DTLAST] = h
    v.clock[C_HIST] = 1.0
    return OK


@nb.njit(cache=True)
def _backup(v, restore):
    """Copy (restore=False) or restore the step-start values of everything a substep changes."""
    bk = v.backup
    o = 0
    for arr in (v.m, v.U, v.m1, v.U1, v.vol, v.vol1, v.spool, v.vlv_state, v.br_mdot, v.br_cum, v.clock):
        for i in range(arr.shape[0]):
            if restore:
                arr[i] = bk[o + i]
            else:
                bk[o + i] = arr[i]
        o += arr.shape[0]


@nb.njit(cache=True)
def network_step(ip, fp, st, wk, dt, heights, rates, deflections, forces):
    """Advance the whole network by dt (s). Inputs at the end of the step: airspring heights (m) and height rates
    (m/s), indexed by airspring; valve sensed deflections (m, + = compression), indexed by valve. Writes airspring
    forces (N) and returns a status code (0 = ok); on failure the state is left at the start of the step."""
    v = unpack(ip, fp, st, wk)
    ns = v.sizes[S_SPR]
    nv = v.sizes[S_VLV]
    for s in range(ns):
        if not (math.isfinite(heights[s]) and math.isfinite(rates[s])):
            v.clock[C_STATUS] = ERR_NONFINITE
            return ERR_NONFINITE
    for j in range(nv):
        if not math.isfinite(deflections[j]):
            v.clock[C_STATUS] = ERR_NONFINITE
            return ERR_NONFINITE
    _backup(v, False)
    status = OK
    for level in range(MAX_SUBSTEP_LEVEL + 1):
        nsub = 1 << level
        h = dt / nsub
        status = OK
        for i in range(nsub):
            w = (i + 1.0) / nsub
            for s in range(ns):
                v.sub_h[s] = v.h_in[s] + w * (heights[s] - v.h_in[s])
                v.sub_hd[s] = v.hd_in[s] + w * (rates[s] - v.hd_in[s])
            for j in range(nv):
                v.sub_x[j] = v.x_in[j] + w * (deflections[j] - v.x_in[j])
            status = _substep(v, h, level > 0 and i == 0)
            if status != OK:
                break
        if status == OK:
            v.clock[C_SUBSTEPS] += nsub - 1
            break
        _backup(v, True)
        for c in range(v.sizes[S_COMP]):
            v.jac_c[c] = 0.0
        if status == ERR_HEIGHT:
            break
    if status != OK:
        update_geometry(v, v.h_in, v.hd_in)
        v.clock[C_STATUS] = status
        return status
    for s in range(ns):
        v.h_in[s] = heights[s]
        v.hd_in[s] = rates[s]
    for j in range(nv):
        v.x_in[j] = deflections[j]
    v.clock[C_T] += dt
    v.clock[C_STEPS] += 1.0
    v.clock[C_STATUS] = OK
    spring_forces(v, heights, rates, forces)
    return OK


@nb.njit(cache=True)
def network_rhs(ip, fp, st, wk, heights, rates, y, dydt):
    """Time derivative of the full state y = (m, U interleaved per node, then spool y, v per valve) at the given
    inputs and the current spool-derived areas: the same equations network_step integrates, for reference solvers.
    Spool inputs are taken from st.x_in (set by the caller). Returns False if y is non-physical or a height is out
    of range."""
    v = unpack(ip, fp, st, wk)
    nn = v.sizes[S_NODES]
    nv = v.sizes[S_VLV]
    for j in range(nv):
        v.spool[4 * j] = y[2 * nn + 2 * j]
        v.spool[4 * j + 1] = y[2 * nn + 2 * j + 1]
    update_areas(v)
    if not update_geometry(v, heights, rates):
        return False
    for c in range(v.sizes[S_COMP]):
        n0 = v.comp_node_ptr[c]
        for i in range(n0, v.comp_node_ptr[c + 1]):
            nd = v.comp_nodes[i]
            j = 2 * (i - n0)
            v.x[j] = y[2 * nd]
            v.x[j + 1] = y[2 * nd + 1]
        if not component_rhs(v, c, v.x, v.res):
            return False
        for i in range(n0, v.comp_node_ptr[c + 1]):
            nd = v.comp_nodes[i]
            j = 2 * (i - n0)
            dydt[2 * nd] = v.res[j]
            dydt[2 * nd + 1] = v.res[j + 1]
    for j in range(nv):
        w = v.vlv_par[N_VPAR * j + V_OMEGA]
        z = v.vlv_par[N_VPAR * j + V_ZETA]
        k = v.vlv_par[N_VPAR * j + V_GAIN]
        u = v.x_in[j] + v.vlv_par[N_VPAR * j + V_OFFSET]
        yy = y[2 * nn + 2 * j]
        vv = y[2 * nn + 2 * j + 1]
        dydt[2 * nn + 2 * j] = vv
        dydt[2 * nn + 2 * j + 1] = k * w * w * u - w * w * yy - 2.0 * z * w * vv
    return True

