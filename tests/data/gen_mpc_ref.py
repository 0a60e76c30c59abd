"""Reference answers for the MPC strategy's QP (tests/unit/test_mpc.c).

The QP of docs/mpc.md, built here densely and on its own (numpy: the
prediction by stepping the discrete model, not the C side's Markov layout)
and solved by scipy's SLSQP to 1e-12, on random states at the paper's speed.
Only the model matrices come from libzmp (zmptools.lib, ctypes): what is
checked is the QP and its solver, not the model.

The same for brake+steer's QP (docs/braking.md): the signed brake force of
each step as N more variables, in the QP's own units (deg, kN: the cost
weighs them so), the moment f T_r/2 stepped through the yaw-moment model
(zmp_model_yaw_moment), cases with the cap below the force in effect
(the ramp down) among them.

    .venv/bin/python tests/data/gen_mpc_ref.py > tests/data/mpc_ref.h
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "python"))
from zmptools import lib as z  # noqa: E402

SPEED, BANK = 26.8, math.radians(8.0)
DT, N, H, Y_MAX, RHO = 0.02, 40, 17, 0.9, 1.0          # zmp_mpc_config_default
MAX_ANGLE, MAX_RATE, PERIOD = math.radians(35.0), math.radians(720.0 / 17.0), 0.01
CASES = 12
# brake+steer: rho_brake of these cases, the build-up tau behind the rate
BCASES, RHO_BRAKE, BRAKE_TAU = 10, 1.0, 0.12


def model():
    v = z.load_vehicle(str(Path(__file__).resolve().parents[2] / "vehicles" / "gmc2500-1989.ini"))
    m = z.build_model(v, SPEED)
    Ad, Bd = (np.array(a) for a in z.discretize(m, DT))
    idx = [1, 2, 3, 4]                          # [V r phidot phi] of [y V r phidot phi psi]
    r0 = z.preview_rows(m, 0.0)
    ht = m.half_track
    c = np.array([r0.kx[i] for i in idx]) / ht
    return (Ad[np.ix_(idx, idx)], Bd[idx, :], c, r0.ku[0] / ht, (r0.ku[1] + r0.h_bank) / ht)


def model_mz():
    """The moment model's reduced ZOH column and its normalised current
    weight (per N m), the arm T_r/2 and the force cap (N)."""
    v = z.load_vehicle(str(Path(__file__).resolve().parents[2] / "vehicles" / "gmc2500-1989.ini"))
    m = z.build_model(v, SPEED)
    mm = z.yaw_moment_model(v, m)
    _, Bd = (np.array(a) for a in z.discretize(mm, DT))
    r0 = z.preview_rows(mm, 0.0)
    ht = m.half_track
    return Bd[[1, 2, 3, 4], 1], r0.ku[1] / ht, ht, z.brake_force_cap(v)


def predict_b(mdl, mz, x0, d, f, bank):
    """yZMP_k, k = 0..N, for steering d[k] (deg) and force f[k] (kN) on step
    k (the last held)."""
    ad, bd, c, dd, e = mdl
    bmz, emz, arm, _ = mz
    x, ys = np.array(x0, float), []
    for k in range(N + 1):
        dk, mk = math.radians(d[min(k, N - 1)]), f[min(k, N - 1)] * 1e3 * arm
        ys.append(c @ x + dd * dk + e * bank + emz * mk)
        if k < N:
            x = ad @ x + bd[:, 0] * dk + bd[:, 1] * bank + bmz * mk
    return np.array(ys)


def solve_b(mdl, mz, x0, now, drv, fnow, cap, bank):
    """The brake+steer QP in deg and kN: z = [d_0..d_{N-1}, f_0..f_{N-1}]."""
    fmax = mz[3] / 1e3
    rate_f = fmax / BRAKE_TAU
    now_d, drv_d = math.degrees(now), math.degrees(drv)

    def J(p):
        d, f = p[:N], p[N:]
        dif = np.diff(np.concatenate([[now_d], d]))
        return float(np.sum((d - drv_d) ** 2) + RHO * np.sum(dif ** 2) + RHO_BRAKE * np.sum(f ** 2))

    def dJ(p):
        d, f = p[:N], p[N:]
        dif = np.diff(np.concatenate([[now_d], d]))
        g = 2 * (d - drv_d) + 2 * RHO * dif
        g[:-1] -= 2 * RHO * dif[1:]
        return np.concatenate([g, 2 * RHO_BRAKE * f])

    def yv(p):
        return predict_b(mdl, mz, x0, p[:N], p[N:], bank)

    base = yv(np.zeros(2 * N))
    G = np.stack([yv(np.eye(2 * N)[j]) - base for j in range(2 * N)], axis=1)
    Gc, bc = G[:H + 1], base[:H + 1]
    Dm = np.eye(N) - np.eye(N, k=-1)
    Z = np.zeros((N, N))
    Dd, Df = np.hstack([Dm, Z]), np.hstack([Z, Dm])
    e0, f0 = np.zeros(N), np.zeros(N)
    e0[0], f0[0] = now_d, fnow / 1e3
    rate = np.full(N, math.degrees(MAX_RATE) * DT)
    rate[0] = math.degrees(MAX_RATE) * PERIOD
    frate = np.full(N, rate_f * DT)
    frate[0] = rate_f * PERIOD
    ramp = abs(fnow) / 1e3 - rate_f * (PERIOD + DT * np.arange(N))
    fb = np.maximum(cap / 1e3, ramp)
    cons = [{"type": "ineq", "fun": lambda p: Y_MAX - (Gc @ p + bc), "jac": lambda p: -Gc},
            {"type": "ineq", "fun": lambda p: Y_MAX + (Gc @ p + bc), "jac": lambda p: Gc},
            {"type": "ineq", "fun": lambda p: rate - (Dd @ p - e0), "jac": lambda p: -Dd},
            {"type": "ineq", "fun": lambda p: rate + (Dd @ p - e0), "jac": lambda p: Dd},
            {"type": "ineq", "fun": lambda p: frate - (Df @ p - f0), "jac": lambda p: -Df},
            {"type": "ineq", "fun": lambda p: frate + (Df @ p - f0), "jac": lambda p: Df}]
    amax = math.degrees(MAX_ANGLE)
    bounds = [(-amax, amax)] * N + [(-b, b) for b in fb]
    p0 = np.concatenate([np.full(N, now_d), np.clip(np.full(N, fnow / 1e3), -fb, fb)])
    r = minimize(J, p0, jac=dJ, constraints=cons, bounds=bounds,
                 method="SLSQP", options={"ftol": 1e-14, "maxiter": 2000})
    return r.x, r.fun, r.success


def draw(rng):
    """A state of a truck turning toward lift (roll and yaw of one sign),
    the steering in effect and the driver's."""
    s = rng.choice([-1.0, 1.0])
    x0 = np.array([s * rng.uniform(-1.0, 1.0), s * rng.uniform(0.05, 0.35),
                   s * rng.uniform(0.0, 0.4), s * rng.uniform(0.01, 0.07)])
    drv = s * rng.uniform(0.02, 0.15)
    return x0, drv * rng.uniform(0.6, 1.0), drv


def brake_cases(mdl):
    mz = model_mz()
    rng = np.random.default_rng(12)
    rows = []
    while len(rows) < BCASES:
        x0, now, drv = draw(rng)
        fnow = mz[3] * rng.uniform(-0.5, 0.5)
        # every third case: the cap below the force in effect (ramp down)
        cap = 0.0 if len(rows) % 3 == 2 else mz[3]
        yd = predict(mdl, x0, np.full(N, drv), BANK)
        if np.max(np.abs(yd[:H + 1])) <= Y_MAX:
            continue
        plan, obj, ok = solve_b(mdl, mz, x0, now, drv, fnow, cap, BANK)
        yp = predict_b(mdl, mz, x0, plan[:N], plan[N:], BANK)
        if not ok or np.max(np.abs(yp[:H + 1])) > Y_MAX + 1e-9:
            continue
        rows.append((x0, now, drv, fnow, cap, plan, obj))
    return mz, rows


def predict(mdl, x0, plan, bank):
    """yZMP_k, k = 0..N, for steering plan[k] on step k (the last held)."""
    ad, bd, c, d, e = mdl
    x, ys = np.array(x0, float), []
    for k in range(N + 1):
        dk = plan[min(k, N - 1)]
        ys.append(c @ x + d * dk + e * bank)
        if k < N:
            x = ad @ x + bd[:, 0] * dk + bd[:, 1] * bank
    return np.array(ys)


def solve(mdl, x0, now, drv, bank):
    def J(p):
        dif = np.diff(np.concatenate([[now], p]))
        return float(np.sum((p - drv) ** 2) + RHO * np.sum(dif ** 2))

    def dJ(p):
        dif = np.diff(np.concatenate([[now], p]))
        g = 2 * (p - drv) + 2 * RHO * dif
        g[:-1] -= 2 * RHO * dif[1:]
        return g

    # yZMP is affine in the plan: its rows by finite differences of predict
    base = predict(mdl, x0, np.zeros(N), bank)
    G = np.stack([predict(mdl, x0, np.eye(N)[j], bank) - base for j in range(N)], axis=1)
    Gc, bc = G[:H + 1], base[:H + 1]
    Dm = np.eye(N) - np.eye(N, k=-1)
    e0 = np.zeros(N)
    e0[0] = now
    rate = np.full(N, MAX_RATE * DT)
    rate[0] = MAX_RATE * PERIOD
    cons = [{"type": "ineq", "fun": lambda p: Y_MAX - (Gc @ p + bc), "jac": lambda p: -Gc},
            {"type": "ineq", "fun": lambda p: Y_MAX + (Gc @ p + bc), "jac": lambda p: Gc},
            {"type": "ineq", "fun": lambda p: rate - (Dm @ p - e0), "jac": lambda p: -Dm},
            {"type": "ineq", "fun": lambda p: rate + (Dm @ p - e0), "jac": lambda p: Dm}]
    p0 = np.full(N, now)
    r = minimize(J, p0, jac=dJ, constraints=cons, bounds=[(-MAX_ANGLE, MAX_ANGLE)] * N,
                 method="SLSQP", options={"ftol": 1e-14, "maxiter": 1000})
    return r.x, r.fun, r.success


def main() -> int:
    mdl = model()
    rng = np.random.default_rng(11)
    rows = []
    while len(rows) < CASES:
        x0, now, drv = draw(rng)
        yd = predict(mdl, x0, np.full(N, drv), BANK)
        if np.max(np.abs(yd[:H + 1])) <= Y_MAX:
            continue                    # the driver's input is safe: no QP
        plan, obj, ok = solve(mdl, x0, now, drv, BANK)
        yp = predict(mdl, x0, plan, BANK)
        if not ok or np.max(np.abs(yp[:H + 1])) > Y_MAX + 1e-9:
            continue                    # infeasible: the fallback's test, not this one
        rows.append((x0, now, drv, plan, obj))
    out = ["/* Generated by tests/data/gen_mpc_ref.py (numpy/scipy SLSQP); do not edit. */",
           "#ifndef ZMP_MPC_REF_H", "#define ZMP_MPC_REF_H", "",
           f"#define ZMP_MPC_REF_CASES {CASES}", f"#define ZMP_MPC_REF_N {N}",
           f"#define ZMP_MPC_REF_HORIZON {H}", f"static const double zmp_mpc_ref_speed = {SPEED!r};",
           f"static const double zmp_mpc_ref_bank = {BANK!r};",
           "/* x0[4], delta_now, delta_driver (rad) */",
           "static const double zmp_mpc_ref_in[ZMP_MPC_REF_CASES][6] = {"]
    out += ["  { " + ", ".join(f"{float(v)!r}" for v in list(x0) + [now, drv]) + " },"
            for x0, now, drv, _, _ in rows]
    out += ["};", "/* the optimal plan, rad, and the objective (rad^2) */",
            "static const double zmp_mpc_ref_plan[ZMP_MPC_REF_CASES][ZMP_MPC_REF_N] = {"]
    out += ["  { " + ", ".join(f"{float(v)!r}" for v in plan) + " }," for _, _, _, plan, _ in rows]
    out += ["};", "static const double zmp_mpc_ref_obj[ZMP_MPC_REF_CASES] = {"]
    out += [f"  {float(obj)!r}," for *_, obj in rows]
    mz, brows = brake_cases(mdl)
    out += ["};", "", "/* brake+steer (zmp_mpc_step_brake), rho_brake and the force cap / rate */",
            f"#define ZMP_MPCB_REF_CASES {BCASES}",
            f"static const double zmp_mpcb_ref_rho_brake = {RHO_BRAKE!r};",
            f"static const double zmp_mpcb_ref_force_max = {mz[3]!r};",
            f"static const double zmp_mpcb_ref_rate = {mz[3] / BRAKE_TAU!r};",
            "/* x0[4], delta_now, delta_driver (rad), force_now, cap (N) */",
            "static const double zmp_mpcb_ref_in[ZMP_MPCB_REF_CASES][8] = {"]
    out += ["  { " + ", ".join(f"{float(v)!r}" for v in list(x0) + [now, drv, fnow, cap]) + " },"
            for x0, now, drv, fnow, cap, _, _ in brows]
    out += ["};", "/* the optimal plan: steering (deg) then force (kN); the objective */",
            "static const double zmp_mpcb_ref_plan[ZMP_MPCB_REF_CASES][2 * ZMP_MPC_REF_N] = {"]
    out += ["  { " + ", ".join(f"{float(v)!r}" for v in plan) + " }," for *_, plan, _ in brows]
    out += ["};", "static const double zmp_mpcb_ref_obj[ZMP_MPCB_REF_CASES] = {"]
    out += [f"  {float(obj)!r}," for *_, obj in brows]
    out += ["};", "", "#endif", ""]
    sys.stdout.write("\n".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
