#!/usr/bin/env python3
"""Independent reference values for the libzmp unit tests.

Implements, straight from Stankiewicz, Brown & Brennan (ASME JDSMC 137, 2015),
sections 2-3, with no code shared with the C library:

  * the 3-DOF roll model of Eqs. (3)-(11) and its first-order tire-lag variant,
  * the yZMP output rows of Eq. (14) and the previewed rows of Eq. (25),
  * the preview matrices A_p = e^{AT} and B_p = int_0^T e^{As} ds B (exact, via
    the Van Loan block exponential, evaluated in 50-digit decimal arithmetic
    and checked against scipy.linalg.expm), the paper's series of Eq. (19) and
    its Euler sum of Eq. (30),
  * the zero-order-hold discrete model, SSF (Eq. 31), a reference simulation
    of the paper's Fig. 5/6(b) case and steady-state Kalman gains,

and writes them to reference.h as C arrays.

Run from the repository root:
    .venv/bin/python tests/data/gen_reference.py
It rewrites tests/data/reference.h (byte-identical on every run: no
timestamps, fixed formatting) and prints a short summary.
"""

import os
import sys
from decimal import Decimal, getcontext
from fractions import Fraction

import numpy as np
import scipy
import scipy.linalg as sla
from scipy.integrate import solve_ivp

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "reference.h")
CMD = ".venv/bin/python tests/data/gen_reference.py"

# --------------------------------------------------------------------------
# Vehicle parameters: paper Table 2 (1989 GMC 2500 pick-up), with a and b
# exchanged: the table prints a = 1.895, b = 1.459, which makes the truck
# oversteer with a critical speed near 31 m/s and cannot reproduce the
# paper's results; a = 1.459 m (CG to front axle), b = 1.895 m does.
# --------------------------------------------------------------------------
GMC = dict(
    m=3255.0, m_s=2956.0, a=1.459, b=1.895, h=1.234, h_sr=0.781,
    c_f=-120000.0, c_r=-120000.0, t_r=1.615,
    i_xx=1830.0, i_yy=6488.0, i_zz=7913.0, i_xz=500.0,
    d_phi=4500.0, k_phi=145330.0, g=9.81,
    sigma_f=0.7, sigma_r=0.23,
)
# Table 3 variants: h lowered, roll-centre height h - h_sr = 0.453 m kept
# (Table 3's own h_sr column has h_sr > h, which is impossible).
V2 = dict(GMC, h=1.0, h_sr=0.547)
V3 = dict(GMC, h=0.7, h_sr=0.247)
VARIANTS = [("gmc2500", GMC), ("gmc2500_v2", V2), ("gmc2500_v3", V3)]


# --------------------------------------------------------------------------
# Models
# --------------------------------------------------------------------------
def exact(p, U):
    """Parameters and speed as exact rationals of their double values, so the
    model matrices below are the correctly rounded values of M^-1 N, M^-1 F
    for the doubles the C library sees."""
    return {k: Fraction(v) for k, v in p.items()}, Fraction(U)


def solve_exact(M, R):
    """M^-1 R by Gauss-Jordan elimination in rational arithmetic; float result."""
    n = M.shape[0]
    W = [[Fraction(x) for x in M[i]] + [Fraction(x) for x in R[i]] for i in range(n)]
    for c in range(n):
        piv = next(i for i in range(c, n) if W[i][c] != 0)
        W[c], W[piv] = W[piv], W[c]
        inv = 1 / W[c][c]
        W[c] = [x * inv for x in W[c]]
        for i in range(n):
            if i != c and W[i][c] != 0:
                f = W[i][c]
                W[i] = [x - f * y for x, y in zip(W[i], W[c])]
    return np.array([[float(x) for x in row[n:]] for row in W])


def roll_interior(p, U):
    """M_int, N_int, F_int of Eqs. (5)-(7); interior state [V r phidot phi].

    Rows: lateral force, roll moment, yaw moment, phi kinematics."""
    p, U = exact(p, U)
    m, ms, hs = p["m"], p["m_s"], p["h_sr"]
    a, b, cf, cr = p["a"], p["b"], p["c_f"], p["c_r"]
    ixx, izz, ixz = p["i_xx"], p["i_zz"], p["i_xz"]
    g = p["g"]
    M = np.array([
        [m, 0.0, ms * hs, 0.0],
        [ms * hs, -ixz, ixx + ms * hs ** 2, 0.0],
        [0.0, izz, -ixz, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ])
    N = np.array([
        [(-cf - cr) / U, m * U + (b * cr - a * cf) / U, 0.0, 0.0],
        [0.0, ms * hs * U, p["d_phi"], p["k_phi"] - ms * hs * g],
        [(b * cr - a * cf) / U, (-a * a * cf - b * b * cr) / U, 0.0, 0.0],
        [0.0, 0.0, -1.0, 0.0],
    ])
    F = np.array([
        [-cf, m * g],
        [0.0, ms * hs * g],
        [-a * cf, 0.0],
        [0.0, 0.0],
    ])
    return M, N, F


def roll_int_ab(p, U):
    M, N, F = roll_interior(p, U)
    return solve_exact(M, -N), solve_exact(M, F)   # Eqs. (8), (9)


def embed(Aint, Bint, U, nx):
    """Eqs. (10)-(11): full state [y V r phidot phi psi (Fyf Fyr)].

    ydot = V + U psi, psidot = r; interior rows occupy indices 1..4 (and 6, 7
    for the tire forces)."""
    A = np.zeros((nx, nx))
    B = np.zeros((nx, 2))
    inner = [1, 2, 3, 4] + list(range(6, nx))
    A[0, 1] = 1.0
    A[0, 5] = U
    A[5, 2] = 1.0
    for i, fi in enumerate(inner):
        for j, fj in enumerate(inner):
            A[fi, fj] = Aint[i, j]
        B[fi, :] = Bint[i, :]
    return A, B


def roll_ab(p, U):
    Ai, Bi = roll_int_ab(p, U)
    return embed(Ai, Bi, U, 6)


def lag_int_ab(p, U, sigma_f=None, sigma_r=None):
    """Tire-lag interior model, state [V r phidot phi Fyf Fyr].

    Lateral:  m Vdot + m_s h_sr phiddot + m U r = Fyf + Fyr + m g phi_t
    Roll:     m_s h_sr Vdot - I_xz rdot + (I_xx + m_s h_sr^2) phiddot
              + m_s h_sr U r + D phidot + (K - m_s h_sr g) phi = m_s h_sr g phi_t
    Yaw:      I_zz rdot - I_xz phiddot = a Fyf - b Fyr
    Tires:    (sigma/U) Fdot + F = C alpha,
              alpha_f = (V + a r)/U - delta, alpha_r = (V - b r)/U."""
    sf = Fraction(p["sigma_f"] if sigma_f is None else sigma_f)
    sr = Fraction(p["sigma_r"] if sigma_r is None else sigma_r)
    p, U = exact(p, U)
    m, ms, hs = p["m"], p["m_s"], p["h_sr"]
    a, b, cf, cr = p["a"], p["b"], p["c_f"], p["c_r"]
    ixx, izz, ixz = p["i_xx"], p["i_zz"], p["i_xz"]
    g = p["g"]
    M = np.zeros((6, 6), dtype=object)
    N = np.zeros((6, 6), dtype=object)
    F = np.zeros((6, 2), dtype=object)
    # lateral
    M[0, 0], M[0, 2] = m, ms * hs
    N[0, 1], N[0, 4], N[0, 5] = m * U, -1.0, -1.0
    F[0, 1] = m * g
    # roll
    M[1, 0], M[1, 1], M[1, 2] = ms * hs, -ixz, ixx + ms * hs ** 2
    N[1, 1], N[1, 2], N[1, 3] = ms * hs * U, p["d_phi"], p["k_phi"] - ms * hs * g
    F[1, 1] = ms * hs * g
    # yaw
    M[2, 1], M[2, 2] = izz, -ixz
    N[2, 4], N[2, 5] = -a, b
    # phi kinematics
    M[3, 3] = 1.0
    N[3, 2] = -1.0
    # tires: (sigma/U) Fdot + F - C (V + a r)/U = -C delta (front)
    M[4, 4] = sf / U
    N[4, 0], N[4, 1], N[4, 4] = -cf / U, -cf * a / U, 1.0
    F[4, 0] = -cf
    M[5, 5] = sr / U
    N[5, 0], N[5, 1], N[5, 5] = -cr / U, cr * b / U, 1.0
    return solve_exact(M, -N), solve_exact(M, F)


def lag_ab(p, U):
    Ai, Bi = lag_int_ab(p, U)
    return embed(Ai, Bi, U, 8)


# --------------------------------------------------------------------------
# yZMP rows (Eqs. 14 and 25)
# --------------------------------------------------------------------------
def zmp_cd(p, U, nx):
    c = np.zeros(nx)
    d = np.zeros(nx)
    c[1] = -p["h_sr"] / p["g"]                 # on Vdot (part of a_Gy)
    c[3] = -p["i_xx"] / (p["m"] * p["g"])      # on phiddot
    d[2] = -p["h_sr"] * U / p["g"]             # U r part of a_Gy
    d[4] = p["h_sr"]                           # roll angle
    return c, d


def _block(A, B, T):
    n, k = B.shape
    Z = np.zeros((n + k, n + k))
    Z[:n, :n] = A * T
    Z[:n, n:] = B * T
    return Z


def vanloan(A, B, T):
    """A_p = e^{AT}, B_p = int_0^T e^{As} ds B from the exponential of the Van
    Loan block [[A, B], [0, 0]] T, computed in 50-digit arithmetic (see
    expm_decimal) and rounded to double."""
    n = A.shape[0]
    E = expm_decimal(_block(A, B, T))
    return E[:n, :n], E[:n, n:]


def vanloan_scipy(A, B, T):
    n = A.shape[0]
    E = sla.expm(_block(A, B, T))
    return E[:n, :n], E[:n, n:]


def preview_rows(p, A, B, U, T):
    """yZMP(t+T) = kx.x + ku.u + h_sr phi_t."""
    c, d = zmp_cd(p, U, A.shape[0])
    Ap, Bp = vanloan(A, B, T)
    g = c @ A + d
    return g @ Ap, g @ Bp + c @ B


def bp_series(A, B, T, nterms):
    """Eq. (19) truncated after nterms terms k = 1..nterms, B_p = Psi T B."""
    n = A.shape[0]
    TA = T * A
    term = np.eye(n)
    psi = np.eye(n)
    for k in range(1, nterms + 1):
        term = term @ TA / (k + 1)
        psi = psi + term
    return psi @ B * T


def bp_euler(A, B, T, tau):
    """Eq. (30): sum_{m=0}^{n-1} (I + A tau)^{n-1-m} B tau, n = round(T/tau),
    evaluated by the recursion S <- (I + A tau) S + B tau (n times)."""
    n = int(round(T / tau))
    F = np.eye(A.shape[0]) + A * tau
    S = np.zeros_like(B)
    Bt = B * tau
    for _ in range(n):
        S = F @ S + Bt
    return S, n


def relerr(X, ref):
    return float(np.max(np.abs(X - ref)) / np.max(np.abs(ref)))


# --------------------------------------------------------------------------
# Matrix exponential in 50-digit decimal arithmetic: Taylor series with
# scaling and squaring on the exact double matrix.  The reference then does
# not depend on scipy's Pade code (the same algorithm the C library uses), and
# it stays correct for the badly scaled tire-lag model (states in rad/s next
# to forces in N), where scipy.linalg.expm is off by about 2e-12.  Raising the
# precision to 80 digits changes no double of the output.
# --------------------------------------------------------------------------
def _dmul(X, Y):
    n, k, m = len(X), len(Y), len(Y[0])
    return [[sum((X[i][l] * Y[l][j] for l in range(k)), Decimal(0))
             for j in range(m)] for i in range(n)]


def expm_decimal(Z):
    getcontext().prec = 50
    n = Z.shape[0]
    X = [[Decimal(float(Z[i, j])) for j in range(n)] for i in range(n)]
    norm = max(sum(abs(v) for v in row) for row in X)
    s = 0
    while norm > Decimal("0.25"):
        norm /= 2
        s += 1
    scale = Decimal(2) ** s
    X = [[v / scale for v in row] for row in X]
    E = [[Decimal(int(i == j)) for j in range(n)] for i in range(n)]
    term = [row[:] for row in E]
    tiny = Decimal("1e-55")
    for k in range(1, 200):
        term = _dmul(term, X)
        term = [[v / k for v in row] for row in term]
        E = [[E[i][j] + term[i][j] for j in range(n)] for i in range(n)]
        if max(abs(v) for row in term for v in row) < tiny:
            break
    for _ in range(s):
        E = _dmul(E, E)
    return np.array([[float(v) for v in row] for row in E])


def vanloan_check(A, B, T):
    """Max-norm relative difference of scipy.linalg.expm's Van Loan result
    from the 50-digit one, for A_p and B_p."""
    ah, bh = vanloan(A, B, T)
    a_s, b_s = vanloan_scipy(A, B, T)
    return relerr(a_s, ah), relerr(b_s, bh)


# --------------------------------------------------------------------------
# Steering of Eq. (26) and the reference simulation
# --------------------------------------------------------------------------
def steer_eq26(A, f, t):
    if t <= 0.0:
        return 0.0
    if t <= 1.0 / (2.0 * f):
        return A / 2.0 * np.sin(2.0 * np.pi * f * t - np.pi / 2.0) + A / 2.0
    return A


def simulate(p, U, bank, amp, freq, dt, t_end):
    A, B = roll_ab(p, U)
    Ad, Bd = vanloan(A, B, dt)
    kx, ku = preview_rows(p, A, B, U, 0.0)
    half = p["t_r"] / 2.0
    n = int(round(t_end / dt))
    x = np.zeros(6)
    ys = np.empty(n + 1)
    for k in range(n + 1):
        u = np.array([steer_eq26(amp, freq, k * dt), bank])
        ys[k] = (kx @ x + ku @ u + p["h_sr"] * bank) / half
        x = Ad @ x + Bd @ u
    return ys


# --------------------------------------------------------------------------
# Steady-state Kalman gain on the reduced roll model
# --------------------------------------------------------------------------
KF_Q = np.array([1e-4, 1e-5, 1e-4, 1e-6])
KF_R = np.array([0.005 ** 2, 0.005 ** 2, 0.05 ** 2])
KF_DT = 0.01


def kalman(p, U):
    Ai, Bi = roll_int_ab(p, U)
    Ad, Bd = vanloan(Ai, Bi, KF_DT)
    C = np.zeros((3, 4))
    C[0, 1] = 1.0
    C[1, 2] = 1.0
    C[2, :] = Ai[0, :]
    C[2, 1] += U                      # a_y = Vdot + U r  (Eq. 13)
    D = np.zeros((3, 2))
    D[2, :] = Bi[0, :]
    Q = np.diag(KF_Q)
    R = np.diag(KF_R)
    P = sla.solve_discrete_are(Ad.T, C.T, Q, R)   # a-priori covariance
    S = C @ P @ C.T + R
    L = np.linalg.solve(S.T, (P @ C.T).T).T        # P C^T S^-1
    # checks: Riccati residual and stable a-priori error dynamics
    res = Ad @ (P - P @ C.T @ np.linalg.solve(S, C @ P)) @ Ad.T + Q - P
    assert np.max(np.abs(res)) <= 1e-10 * np.max(np.abs(P)), "DARE residual"
    rho = max(abs(np.linalg.eigvals(Ad @ (np.eye(4) - L @ C))))
    assert rho < 1.0
    # independent check: iterate the Riccati recursion to its fixed point
    Pi = np.eye(4)
    for _ in range(20000):
        Si = C @ Pi @ C.T + R
        Pn = Ad @ (Pi - Pi @ C.T @ np.linalg.solve(Si, C @ Pi)) @ Ad.T + Q
        if np.max(np.abs(Pn - Pi)) <= 1e-16 * np.max(np.abs(Pn)):
            Pi = Pn
            break
        Pi = Pn
    Li = Pi @ C.T @ np.linalg.inv(C @ Pi @ C.T + R)
    assert relerr(Li, L) < 1e-9, relerr(Li, L)
    return dict(Ad=Ad, Bd=Bd, C=C, D=D, P=P, L=L, rho=rho)


# --------------------------------------------------------------------------
# C output
# --------------------------------------------------------------------------
def fmt(v):
    v = float(v)
    if v == 0.0:
        return "0.0"                  # also folds -0.0
    s = "%.17g" % v
    if not any(ch in s for ch in ".eEn"):
        s += ".0"
    return s


def c_init(a):
    a = np.asarray(a, dtype=float)
    if a.ndim == 0:
        return fmt(a)
    if a.ndim == 1:
        return "{" + ", ".join(fmt(v) for v in a) + "}"
    return "{\n" + ",\n".join(c_init(x) for x in a) + "}"


class Header:
    def __init__(self):
        self.parts = []

    def raw(self, text):
        self.parts.append(text)

    def arr(self, name, value, comment):
        value = np.asarray(value, dtype=float)
        dims = "".join("[%d]" % d for d in value.shape)
        body = comment.strip().split("\n")
        if len(body) == 1:
            lines = ["/* %s */" % body[0]]
        else:
            lines = ["/* " + body[0]] + [" * " + b for b in body[1:]] + [" */"]
        self.parts.append("\n".join(lines))
        self.parts.append("static const double %s%s = %s;\n"
                          % (name, dims, c_init(value)))

    def text(self):
        return "\n".join(self.parts) + "\n"


def main():
    np.set_printoptions(precision=6, suppress=False, linewidth=120)
    p = GMC

    # ---- sanity: eigenvalues of the roll model at 26.8 m/s ---------------
    A268, B268 = roll_ab(p, 26.8)
    ev = np.linalg.eigvals(A268)
    ev = ev[np.lexsort((ev.imag, np.round(ev.real, 9)))]
    zeros = [e for e in ev if abs(e) < 1e-9]
    assert len(zeros) == 2, ev
    pairs = sorted([e for e in ev if e.imag > 1e-9], key=lambda e: e.imag)
    assert len(pairs) == 2, ev
    for e, want in zip(pairs, (-2.7 + 2.9j, -2.6 + 7.3j)):
        assert abs(e.real - want.real) < 0.1 and abs(e.imag - want.imag) < 0.1, ev

    # ---- sigma -> 0 reduces the lag model to the roll model --------------
    for U in (5.0, 10.0, 26.8, 45.0):
        Ar, Br = roll_int_ab(p, U)
        Al, Bl = lag_int_ab(p, U)
        # quasi-steady tire forces (Fdot = 0): exact for any sigma
        A11, A12, A21, A22 = Al[:4, :4], Al[:4, 4:], Al[4:, :4], Al[4:, 4:]
        B1, B2 = Bl[:4], Bl[4:]
        Ared = A11 - A12 @ np.linalg.solve(A22, A21)
        Bred = B1 - A12 @ np.linalg.solve(A22, B2)
        assert relerr(Ared, Ar) < 1e-12 and relerr(Bred, Br) < 1e-12
        # and the slow poles converge as sigma -> 0
        As, _ = lag_int_ab(p, U, 1e-7, 1e-7)
        evs = np.linalg.eigvals(As)
        slow = np.sort_complex(evs[np.argsort(abs(evs))[:4]])
        evr = np.sort_complex(np.linalg.eigvals(Ar))
        assert np.max(abs(slow - evr)) < 1e-4 * np.max(abs(evr)), (slow, evr)

    h = Header()
    h.raw("""/*
 * reference.h - independent reference values for the libzmp unit tests.
 *
 * GENERATED by tests/data/gen_reference.py; do not edit.  Regenerate from the
 * repository root with
 *     %s
 * (numpy %s, scipy %s).  The output is deterministic: running the
 * generator again gives a byte-identical file.
 *
 * Source: Stankiewicz, Brown & Brennan, ASME JDSMC 137 (2015), sections 2-3,
 * implemented in Python from the equations alone (no code shared with lib/).
 *
 * Vehicle: paper Table 2 (1989 GMC 2500) with a = 1.459 m, b = 1.895 m (the
 * table swaps them, see the zmp_ref_gmc_* values below), sigma_f = 0.7 m,
 * sigma_r = 0.23 m, g = 9.81 m/s^2.  Cornering stiffness negative: F_y = C alpha,
 * alpha_f = (V + a r)/U - delta, alpha_r = (V - b r)/U.
 *
 * Conventions (SI units, radians, matrices row-major as [row][col]):
 *   roll model state  x = [y V r phidot phi psi]        (m, m/s, rad/s, rad/s, rad, rad)
 *   tire-lag state    x = [y V r phidot phi psi Fyf Fyr] (... , N, N)
 *   input             u = [delta phi_t]                  (rad road-wheel angle, rad bank)
 *   xdot = A x + B u (Eqs. 5-11); lag model: (sigma/U) dF/dt + F = C alpha.
 *   A_p = expm(A T), B_p = int_0^T expm(A s) ds B: the exponential of the
 *   Van Loan block [[A, B], [0, 0]] T, computed in 50-digit decimal arithmetic
 *   (Taylor series with scaling and squaring) and rounded to double.  The
 *   discrete models, preview rows and simulation use the same exponential.
 *   Preview rows (Eq. 25, T = 0 gives Eq. 14), yZMP in metres:
 *     yZMP(t+T) = kx.x + ku.u + h_sr*phi_t
 *     kx = (c A + d) A_p,  ku = (c A + d) B_p + c B
 *     c = [0, -h_sr/g, 0, -I_xx/(m g), 0, 0 (,0,0)]   (weights on xdot)
 *     d = [0, 0, -h_sr U/g, 0, h_sr, 0 (,0,0)]        (weights on x)
 *   Normalised yZMP = yZMP / (T_r/2); wheel lift when |normalised| >= 1.
 *
 * Tolerances the tests should use (err = max|got - ref| / max|ref| over the
 * whole array, "max-norm relative"):
 *   ZMP_REF_TOL_MODEL   A, B, A_d, B_d, roll-model A_p, B_p exact, kx/ku rows
 *   ZMP_REF_TOL_LAG_PREVIEW  tire-lag A_p, B_p and rows: the lag model mixes
 *                       forces (N) with rates (rad/s), and an unscaled Pade-13
 *                       exponential (scipy.linalg.expm) is off by ~2e-12 there;
 *                       scale the force states before expm to do better
 *   ZMP_REF_TOL_METHOD  series and Euler-sum B_p (relative to their own size;
 *                       rounding differs with the summation order)
 *   ZMP_REF_TOL_SIM     simulation samples, absolute in normalised yZMP
 *   ZMP_REF_TOL_KALMAN  Kalman gains and covariance
 *   SSF values are exact quotients: compare to 1e-15 relative.
 * The relative-error arrays (zmp_ref_*_relerr) describe the approximations;
 * compare them loosely (e.g. same order of magnitude, or within 1e-3 relative),
 * since they are differences of nearly equal numbers for the good cases.
 */
#ifndef ZMP_TESTS_REFERENCE_H
#define ZMP_TESTS_REFERENCE_H

#define ZMP_REF_TOL_MODEL   1e-12
#define ZMP_REF_TOL_LAG_PREVIEW 1e-11
#define ZMP_REF_TOL_METHOD  1e-10
#define ZMP_REF_TOL_SIM     1e-9
#define ZMP_REF_TOL_KALMAN  1e-8
""" % (CMD, np.__version__, scipy.__version__))

    # ---- parameters -------------------------------------------------------
    h.raw("/* ---- vehicle parameters (SI) ---------------------------------------- */")
    for key in ("m", "m_s", "a", "b", "h", "h_sr", "t_r", "i_xx", "i_yy",
                "i_zz", "i_xz", "c_f", "c_r", "k_phi", "d_phi", "g",
                "sigma_f", "sigma_r"):
        h.raw("static const double zmp_ref_gmc_%s = %s;" % (key, fmt(p[key])))
    h.raw("")

    # ---- roll model A, B -------------------------------------------------
    roll_speeds = [5.0, 10.0, 26.8, 45.0]
    RA, RB = zip(*[roll_ab(p, U) for U in roll_speeds])
    h.raw("/* ---- 3-DOF roll model (Eqs. 5-11) ------------------------------------ */")
    h.arr("zmp_ref_roll_speeds", roll_speeds, "speeds U (m/s) of zmp_ref_roll_A/B")
    h.arr("zmp_ref_roll_A", RA, "roll model A (6x6) at each zmp_ref_roll_speeds[i]; state [y V r phidot phi psi]")
    h.arr("zmp_ref_roll_B", RB, "roll model B (6x2) at each zmp_ref_roll_speeds[i]; input [delta phi_t]")
    h.arr("zmp_ref_roll_eig_u26_8_re", [e.real for e in pairs],
          "real parts of the two complex pole pairs of roll A at 26.8 m/s (1/s),\n"
          "by increasing imaginary part (plus two zero eigenvalues)")
    h.arr("zmp_ref_roll_eig_u26_8_im", [e.imag for e in pairs],
          "positive imaginary parts of the same pairs (rad/s)")

    lag_speeds = [10.0, 26.8]
    LA, LB = zip(*[lag_ab(p, U) for U in lag_speeds])
    h.raw("/* ---- tire-lag model --------------------------------------------------- */")
    h.arr("zmp_ref_lag_speeds", lag_speeds, "speeds U (m/s) of zmp_ref_lag_A/B")
    h.arr("zmp_ref_lag_A", LA, "tire-lag model A (8x8); state [y V r phidot phi psi Fyf Fyr]")
    h.arr("zmp_ref_lag_B", LB, "tire-lag model B (8x2); input [delta phi_t]")

    # ---- preview matrices --------------------------------------------------
    roll_cases = [(5.0, 0.1), (26.8, 0.33), (26.8, 2.0), (45.0, 1.5)]
    lag_cases = [(26.8, 0.5), (10.0, 2.0)]
    chk = []
    RAp, RBp = [], []
    for U, T in roll_cases:
        A, B = roll_ab(p, U)
        Ap, Bp = vanloan(A, B, T)
        RAp.append(Ap)
        RBp.append(Bp)
        chk.append(("roll", U, T) + vanloan_check(A, B, T))
    LAp, LBp = [], []
    for U, T in lag_cases:
        A, B = lag_ab(p, U)
        Ap, Bp = vanloan(A, B, T)
        LAp.append(Ap)
        LBp.append(Bp)
        chk.append(("lag", U, T) + vanloan_check(A, B, T))
    worst_roll = max(max(c[3], c[4]) for c in chk if c[0] == "roll")
    worst_lag = max(max(c[3], c[4]) for c in chk if c[0] == "lag")
    assert worst_roll < 1e-14 and worst_lag < 1e-11, chk
    h.raw("/* ---- preview matrices A_p = expm(A T), B_p exact (Van Loan) ------------\n"
          " * scipy.linalg.expm of the same block differs from these by at most\n"
          " * %.1e (roll model) and %.1e (tire-lag model), max-norm relative. */"
          % (worst_roll, worst_lag))
    h.arr("zmp_ref_roll_preview_cases", roll_cases, "(U m/s, T s) of zmp_ref_roll_Ap/Bp")
    h.arr("zmp_ref_roll_Ap", RAp, "roll model A_p = expm(A T) (6x6)")
    h.arr("zmp_ref_roll_Bp", RBp, "roll model B_p = int_0^T expm(A s) ds B (6x2), units of B times s")
    h.arr("zmp_ref_lag_preview_cases", lag_cases, "(U m/s, T s) of zmp_ref_lag_Ap/Bp")
    h.arr("zmp_ref_lag_Ap", LAp, "tire-lag model A_p (8x8)")
    h.arr("zmp_ref_lag_Bp", LBp, "tire-lag model B_p exact (8x2)")

    # ---- preview rows -----------------------------------------------------
    row_cases = [(26.8, 0.0), (26.8, 0.33), (10.0, 1.0), (45.0, 1.5)]
    KX, KU = [], []
    for U, T in row_cases:
        A, B = roll_ab(p, U)
        kx, ku = preview_rows(p, A, B, U, T)
        KX.append(kx)
        KU.append(ku)
    A, B = lag_ab(p, 26.8)
    lkx, lku = preview_rows(p, A, B, 26.8, 0.33)
    h.raw("/* ---- yZMP preview rows (Eq. 25; T = 0 is Eq. 14), metres -------------- */")
    h.arr("zmp_ref_rows_cases", row_cases, "(U m/s, T s) of zmp_ref_rows_kx/ku (roll model)")
    h.arr("zmp_ref_rows_kx", KX, "kx (6): yZMP weights on [y V r phidot phi psi]; m per state unit")
    h.arr("zmp_ref_rows_ku", KU, "ku (2): weights on [delta phi_t] excluding the h_sr*phi_t term; m/rad")
    h.raw("static const double zmp_ref_rows_h_bank = %s; /* h_sr, m/rad */\n" % fmt(p["h_sr"]))
    h.arr("zmp_ref_lag_rows_case", [26.8, 0.33], "(U m/s, T s) of zmp_ref_lag_rows_kx/ku")
    h.arr("zmp_ref_lag_rows_kx", lkx, "kx (8) of the tire-lag model; on Fyf, Fyr in m/N")
    h.arr("zmp_ref_lag_rows_ku", lku, "ku (2) of the tire-lag model, m/rad")

    # ---- series and Euler sum --------------------------------------------
    NTERMS = 20
    TAU = 1e-3
    meth_cases = [(26.8, 0.1), (26.8, 1.5)]
    SER, EUL, SERE, EULE, NEUL = [], [], [], [], []
    for U, T in meth_cases:
        A, B = roll_ab(p, U)
        _, Bp = vanloan(A, B, T)
        s = bp_series(A, B, T, NTERMS)
        e, n = bp_euler(A, B, T, TAU)
        SER.append(s)
        EUL.append(e)
        SERE.append(relerr(s, Bp))
        EULE.append(relerr(e, Bp))
        NEUL.append(n)
    A, B = lag_ab(p, 26.8)
    _, Bp = vanloan(A, B, 0.5)
    ls = bp_series(A, B, 0.5, NTERMS)
    le, ln = bp_euler(A, B, 0.5, TAU)
    lse, lee = relerr(ls, Bp), relerr(le, Bp)
    h.raw("/* ---- the paper's approximations of B_p -----------------------------------\n"
          " * series: Eq. (19), Psi = I + sum_{k=1}^{%d} (T A)^k / (k+1)!, B_p = Psi T B\n"
          " *   (%d terms after the identity), summed in increasing k.\n"
          " * Euler sum: Eq. (30), tau = %g s, n = round(T/tau) terms,\n"
          " *   B_p = sum_{m=0}^{n-1} (I + A tau)^{n-1-m} B tau, evaluated by the\n"
          " *   recursion S <- (I + A tau) S + B tau, n times from S = 0.\n"
          " * relerr = max|B_p(method) - B_p(exact)| / max|B_p(exact)|. */"
          % (NTERMS, NTERMS, TAU))
    h.raw("#define ZMP_REF_SERIES_TERMS %d" % NTERMS)
    h.raw("#define ZMP_REF_EULER_TAU %s\n" % fmt(TAU))
    h.arr("zmp_ref_method_cases", meth_cases, "(U m/s, T s) of the roll-model method arrays")
    h.arr("zmp_ref_roll_bp_series", SER, "roll model B_p by the series of Eq. (19) (6x2)")
    h.arr("zmp_ref_roll_bp_euler", EUL, "roll model B_p by the Euler sum of Eq. (30) (6x2)")
    h.arr("zmp_ref_roll_bp_series_relerr", SERE, "relative error of zmp_ref_roll_bp_series vs exact")
    h.arr("zmp_ref_roll_bp_euler_relerr", EULE, "relative error of zmp_ref_roll_bp_euler vs exact")
    h.arr("zmp_ref_lag_method_case", [26.8, 0.5], "(U m/s, T s) of the lag-model method arrays")
    h.arr("zmp_ref_lag_bp_series", ls, "tire-lag B_p by the series of Eq. (19) (8x2): diverged")
    h.arr("zmp_ref_lag_bp_euler", le, "tire-lag B_p by the Euler sum of Eq. (30) (8x2)")
    h.raw("static const double zmp_ref_lag_bp_series_relerr = %s;" % fmt(lse))
    h.raw("static const double zmp_ref_lag_bp_euler_relerr = %s;\n" % fmt(lee))

    # ---- discrete model ---------------------------------------------------
    Ad1, Bd1 = vanloan(A268, B268, 1e-3)
    Ad10, Bd10 = vanloan(A268, B268, 1e-2)
    h.raw("/* ---- exact zero-order-hold discrete roll model at U = 26.8 m/s ---------\n"
          " * x[k+1] = A_d x[k] + B_d u[k], A_d = expm(A dt), B_d = int_0^dt expm(A s) ds B */")
    h.raw("static const double zmp_ref_disc_speed = %s;" % fmt(26.8))
    h.arr("zmp_ref_disc_Ad_1ms", Ad1, "A_d (6x6) at dt = 1 ms")
    h.arr("zmp_ref_disc_Bd_1ms", Bd1, "B_d (6x2) at dt = 1 ms")
    h.arr("zmp_ref_disc_Ad_10ms", Ad10, "A_d (6x6) at dt = 10 ms")
    h.arr("zmp_ref_disc_Bd_10ms", Bd10, "B_d (6x2) at dt = 10 ms")

    # ---- SSF ---------------------------------------------------------------
    ssf = [v["t_r"] / (2.0 * v["h"]) for _, v in VARIANTS]
    # Table 3 prints 0.654, 0.808, 1.155; T_r/(2h) gives 0.6544, 0.8075, 1.1536
    # (the paper's last digit for #3 is off by one: tests should use 2e-3).
    assert all(abs(x - y) < 2e-3 for x, y in zip(ssf, (0.654, 0.808, 1.155))), ssf
    h.raw("/* ---- static stability factor T_r / (2 h) (Eq. 31) ---------------------- */")
    h.arr("zmp_ref_variant_h", [v["h"] for _, v in VARIANTS],
          "CG height h (m) of the Table 3 variants #1 (original), #2, #3")
    h.arr("zmp_ref_variant_h_sr", [v["h_sr"] for _, v in VARIANTS],
          "h_sr (m) of the variants: roll-centre height h - h_sr = 0.453 m kept")
    h.arr("zmp_ref_ssf", ssf, "SSF of the variants: 0.6544, 0.8075, 1.1536 (Table 3 prints 0.654, 0.808,\n"
          "1.155; check those to 2e-3)")

    # ---- reference simulation ----------------------------------------------
    SIM_DT, SIM_END = 1e-3, 6.0
    amp, freq, bank = np.deg2rad(-8.5), 0.55, np.deg2rad(8.0)
    ys = simulate(p, 26.8, bank, amp, freq, SIM_DT, SIM_END)
    # cross-check the discrete loop against a tight continuous integration
    # with the exact (not held) steering: they differ by the hold's half-step
    # delay only
    Ac, Bc = roll_ab(p, 26.8)
    kx0, ku0 = preview_rows(p, Ac, Bc, 26.8, 0.0)
    tk = np.arange(len(ys)) * SIM_DT
    sol = solve_ivp(lambda t, x: Ac @ x + Bc @ np.array([steer_eq26(amp, freq, t), bank]),
                    (0.0, SIM_END), np.zeros(6), t_eval=tk, method="DOP853",
                    rtol=1e-11, atol=1e-13)
    yc = np.array([(kx0 @ sol.y[:, i] + ku0 @ np.array([steer_eq26(amp, freq, t), bank])
                    + p["h_sr"] * bank) / (p["t_r"] / 2.0) for i, t in enumerate(tk)])
    assert np.max(np.abs(yc - ys)) < 3e-3 and abs(np.max(np.abs(yc)) - np.max(np.abs(ys))) < 1e-4
    t_s = [0.5, 1.0, 1.5, 2.0, 3.0]
    y_s = [ys[int(round(t / SIM_DT))] for t in t_s]
    kpk = int(np.argmax(np.abs(ys)))
    lift = np.nonzero(np.abs(ys) >= 1.0)[0]
    klift = int(lift[0]) if len(lift) else -1
    h.raw("/* ---- reference simulation (paper Figs. 5/6(b), no correction) ----------\n"
          " * GMC truck, U = 26.8 m/s, bank phi_t = 8 deg from t = 0, zero initial\n"
          " * state, exact ZOH at dt = 1 ms: x[k+1] = A_d x[k] + B_d u[k] with\n"
          " * u[k] = [delta(k dt), phi_t]; delta of Eq. (26) with A = -8.5 deg,\n"
          " * f = 0.55 Hz: A/2 sin(2 pi f t - pi/2) + A/2 for 0 < t <= 1/(2f), then A.\n"
          " * Sample k: normalised current yZMP (kx.x[k] + ku.u[k] + h_sr phi_t)/(T_r/2)\n"
          " * with the T = 0 rows (Eq. 14). */")
    h.arr("zmp_ref_sim_t", t_s, "sample times (s)")
    h.arr("zmp_ref_sim_ynorm", y_s, "normalised current yZMP at zmp_ref_sim_t (dimensionless)")
    h.raw("static const double zmp_ref_sim_peak = %s; /* max |ynorm| over k = 0..6000 */"
          % fmt(abs(ys[kpk])))
    h.raw("static const double zmp_ref_sim_peak_t = %s; /* its time, s (k dt) */"
          % fmt(kpk * SIM_DT))
    h.raw("static const double zmp_ref_sim_first_lift_t = %s; /* first k dt with |ynorm| >= 1, s */\n"
          % fmt(klift * SIM_DT))

    # ---- Kalman -----------------------------------------------------------
    kf_speeds = [26.8, 10.0]
    KF = [kalman(p, U) for U in kf_speeds]
    h.raw("/* ---- steady-state discrete Kalman filter on the reduced roll model ------\n"
          " * State xr = [V r phidot phi] (interior rows of Eqs. 8-9), ZOH at dt = 0.01 s.\n"
          " * Measurement z = [r, phidot, a_y], a_y = Vdot + U r (Eq. 13):\n"
          " *   z = C xr + D u,  C = [[0 1 0 0], [0 0 1 0], A_int[0,:] + [0 U 0 0]],\n"
          " *   D = [[0 0], [0 0], B_int[0,:]].\n"
          " * Noise: Q = diag(1e-4, 1e-5, 1e-4, 1e-6) added to the discrete state each\n"
          " * step, R = diag(0.005^2, 0.005^2, 0.05^2) (rad/s, rad/s, m/s^2 squared).\n"
          " * Predictor-corrector form:\n"
          " *   update   x+[k]   = x-[k] + L (z[k] - C x-[k] - D u[k])\n"
          " *   predict  x-[k+1] = A_d x+[k] + B_d u[k]\n"
          " * P is the a-priori (x-) steady covariance, the solution of\n"
          " *   P = A_d (P - P C^T (C P C^T + R)^-1 C P) A_d^T + Q\n"
          " * (scipy.linalg.solve_discrete_are(A_d^T, C^T, Q, R)), and\n"
          " *   L = P C^T (C P C^T + R)^-1.\n"
          " * zmp_ref_kf_rho is the spectral radius of A_d (I - L C). */")
    h.arr("zmp_ref_kf_speeds", kf_speeds, "speeds U (m/s) of the Kalman arrays")
    h.raw("static const double zmp_ref_kf_dt = %s;" % fmt(KF_DT))
    h.arr("zmp_ref_kf_q", KF_Q, "diagonal of Q")
    h.arr("zmp_ref_kf_r", KF_R, "diagonal of R")
    h.arr("zmp_ref_kf_Ad", [k["Ad"] for k in KF], "reduced A_d (4x4)")
    h.arr("zmp_ref_kf_Bd", [k["Bd"] for k in KF], "reduced B_d (4x2)")
    h.arr("zmp_ref_kf_C", [k["C"] for k in KF], "measurement C (3x4)")
    h.arr("zmp_ref_kf_D", [k["D"] for k in KF], "measurement D (3x2)")
    h.arr("zmp_ref_kf_P", [k["P"] for k in KF], "a-priori steady covariance P (4x4)")
    h.arr("zmp_ref_kf_L", [k["L"] for k in KF], "steady Kalman gain L (4x3)")
    h.arr("zmp_ref_kf_rho", [k["rho"] for k in KF], "spectral radius of A_d (I - L C)")

    h.raw("#endif /* ZMP_TESTS_REFERENCE_H */")
    text = h.text()
    with open(OUT, "w", encoding="ascii", newline="\n") as f:
        f.write(text)

    # ---- summary ------------------------------------------------------------
    print("wrote %s (%d bytes)" % (os.path.relpath(OUT), len(text)))
    print("roll A(26.8) eigenvalues:", ", ".join("%.4f%+.4fj" % (e.real, e.imag) for e in ev))
    print("scipy expm vs 50-digit reference, max-norm rel err: roll %.2e, lag %.2e"
          % (worst_roll, worst_lag))
    for (U, T), se, ee, n in zip(meth_cases, SERE, EULE, NEUL):
        print("roll U=%-5g T=%-4g B_p relerr: series(%d) %.2e  euler(n=%d) %.2e"
              % (U, T, NTERMS, se, n, ee))
    print("lag  U=26.8  T=0.5  B_p relerr: series(%d) %.2e  euler(n=%d) %.2e"
          % (NTERMS, lse, ln, lee))
    print("SSF:", ", ".join("%.4f" % s for s in ssf))
    print("sim: ynorm at", ", ".join("%g s: %.4f" % (t, y) for t, y in zip(t_s, y_s)))
    print("sim: peak |ynorm| %.4f at %.3f s; first |ynorm| >= 1 at %.3f s"
          % (abs(ys[kpk]), kpk * SIM_DT, klift * SIM_DT))
    for U, k in zip(kf_speeds, KF):
        print("kalman U=%g: rho(A_d(I-LC)) = %.4f, L =\n%s" % (U, k["rho"], k["L"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
