"""Generate the MPC guard's embedded QP solver with OSQP's code generation.

Run at build time (lib/lib.mk); the output under build/gen/osqp is a build
artefact, never committed, never edited.  The QP (docs/mpc.md) is condensed:
its variables are the steering d_0..d_{N-1} (deg) alone, the predicted
normalised yZMP being affine in them, yZMP_k = free_k + sum_j H_kj d_j:

    min  sum (d_k - d_drv)^2 + rho [(d_0 - d_now)^2 + sum (d_k - d_{k-1})^2]
    s.t. -y_max - free_k <= sum_j H_kj d_j <= y_max - free_k   (k = 0..N)
         |d_0 - d_now| <= rate period, |d_k - d_{k-1}| <= rate dt
         |d_k| <= d_max

(the sparse form with the states as variables needs thousands of ADMM
iterations on the same problems: docs/mpc.md).

A second family (prefix zmp_osqpb{s}_, layout zmp_mpcb_layout.h) is the
brake+steer QP (docs/braking.md): 2N variables, the steering d_k (deg) then
the signed brake force f_k (kN), yZMP_k = free_k + H d + G f, the cost
gaining rho_brake sum f_k^2 and the constraints the brake's rate
(|f_0 - f_now| <= brake_rate period, |f_k - f_{k-1}| <= brake_rate dt) and
amplitude (|f_k| <= cap): 5N+1 rows.  Apart, so that strategy mpc's solver
is generated exactly as before.  Only the sparsity pattern is
fixed here: H depends on the speed and P on rho, so the solver is generated
in embedded mode 2 (matrix updates, numeric refactorisation on the fixed
symbolic one).  The placeholder values are arbitrary non-zeros; lib/mpc.c
writes the real ones before the first solve.  Beside OSQP's files this
writes zmp_mpc_layout.h: for every non-zero of A and P what it stands for,
so that the C side fills the matrices without repeating this layout.

    python lib/mpc_codegen.py OUTDIR [--horizon N] [--slots K]
"""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np
import scipy.sparse as sp

# What an entry of A stands for (codes of zmp_mpc_layout.h and
# zmp_mpcb_layout.h).
ONE, MINUS_ONE, MARKOV, MARKOV_MZ = range(4)


def _rate_and_bound(ents, r: int, N: int, col0: int) -> int:
    """Rate rows (x_k - x_{k-1}, x_0 alone) then bound rows (x_k) of the N
    variables from column col0; returns the next row."""
    for k in range(N):
        ents.append((r, col0 + k, ONE, 0, 0))
        if k >= 1:
            ents.append((r, col0 + k - 1, MINUS_ONE, 0, 0))
        r += 1
    for k in range(N):
        ents.append((r, col0 + k, ONE, 0, 0))
        r += 1
    return r


def layout(N: int, brake: bool = False):
    """Non-zeros of A as (row, col, code, i, j) and P's upper triangle as
    (row, col).  MARKOV (k, j): the yZMP at step k per unit of d_j;
    MARKOV_MZ (k, j) (brake): per unit of f_j, column N + j.  Rows: yZMP
    0..N, steering rate, steering angle (then brake rate, brake bound)."""
    ents = []
    r = 0
    for k in range(N + 1):                 # yZMP at steps 0..N
        for j in range(min(k, N - 1) + 1):
            ents.append((r, j, MARKOV, k, j))
            if brake:
                ents.append((r, N + j, MARKOV_MZ, k, j))
        r += 1
    r = _rate_and_bound(ents, r, N, 0)
    pents = [(k, k) for k in range(N)] + [(k - 1, k) for k in range(1, N)]
    if brake:
        r = _rate_and_bound(ents, r, N, N)
        pents += [(N + k, N + k) for k in range(N)]
    return (2 * N if brake else N), r, ents, pents


def generate(out: str, N: int, slots: int, brake: bool, seed: int, with_src: bool) -> None:
    """One family of solvers (its workspaces, OSQP's sources if with_src)
    and its layout header."""
    import osqp
    n, m, ents, pents = layout(N, brake)
    ents = sorted(ents, key=lambda e: (e[1], e[0]))   # CSC: by column, rows sorted
    rng = np.random.default_rng(seed)
    vals = {ONE: 1.0, MINUS_ONE: -1.0}
    A = sp.csc_matrix((np.array([vals.get(e[2], 0.0) or rng.uniform(0.5, 1.5) for e in ents]),
                       (np.array([e[0] for e in ents]), np.array([e[1] for e in ents]))),
                      shape=(m, n))
    A.sort_indices()
    assert A.nnz == len(ents), "duplicate entries in the layout"
    pents = sorted(pents, key=lambda e: (e[1], e[0]))
    P = sp.csc_matrix((np.array([4.0 if r == c else -1.0 for r, c in pents]),
                       (np.array([e[0] for e in pents]), np.array([e[1] for e in pents]))),
                      shape=(n, n))
    P.sort_indices()
    assert P.nnz == len(pents)
    q = np.zeros(n)
    lo, hi = -np.ones(m), np.ones(m)
    ws = "zmp_osqpb" if brake else "zmp_osqp"
    for s in range(slots):
        solver = osqp.OSQP()
        # Tolerances in the QP's units (deg, normalised yZMP; kN): 1e-3 deg
        # is below any actuator's resolution, 1 N below any brake's, and
        # y_max keeps a margin far larger than 1e-3 of yZMP.  Polishing is
        # off: the embedded code cannot do it.
        solver.setup(P, q, A, lo, hi, verbose=False, eps_abs=1e-3, eps_rel=1e-3,
                     max_iter=4000, polishing=False, warm_starting=True, adaptive_rho=True,
                     check_termination=5)
        solver.codegen(out, parameters="matrices", extension_name=None, force_rewrite=True,
                       prefix=f"{ws}{s}_", include_codegen_src=with_src and s == 0)
    M = "ZMP_MPCB" if brake else "ZMP_MPC"
    name = "zmp_mpcb_layout.h" if brake else "zmp_mpc_layout.h"
    code, prc = ("zmp_mpcb_a_code", "zmp_mpcb_p_rc") if brake else ("zmp_mpc_a_code", "zmp_mpc_p_rc")
    with open(os.path.join(out, name + ".tmp"), "w") as f:
        what = "brake+steer" if brake else "MPC"
        f.write(f"/* Generated by lib/mpc_codegen.py: the {what} QP's layout. Do not edit. */\n")
        f.write(f"#ifndef {M}_LAYOUT_H\n#define {M}_LAYOUT_H\n")
        f.write(f"#define {M}_GEN_N {N}\n")
        f.write(f"#define {M}_GEN_SLOTS {slots}\n")
        f.write(f"#define {M}_GEN_NVAR {n}\n#define {M}_GEN_NCON {m}\n")
        f.write(f"#define {M}_ROW_Y 0\n#define {M}_ROW_RATE {N + 1}\n")
        f.write(f"#define {M}_ROW_ANGLE {2 * N + 1}\n")
        if brake:
            f.write(f"#define {M}_ROW_BRATE {3 * N + 1}\n#define {M}_ROW_BAMP {4 * N + 1}\n")
        f.write(f"#define {M}_GEN_ANNZ {A.nnz}\n#define {M}_GEN_PNNZ {P.nnz}\n")
        if brake:
            f.write("/* codes as zmp_mpc_layout.h's, and ZMP_MPCB_A_MARKOV_MZ: per unit of f_j */\n"
                    "enum { ZMP_MPCB_A_MARKOV_MZ = 3 };\n")
        else:
            f.write("enum { ZMP_MPC_A_ONE, ZMP_MPC_A_MINUS_ONE, ZMP_MPC_A_MARKOV };\n")
        f.write("/* per non-zero of A in CSC order: code, i, j */\n")
        f.write(f"static const unsigned short {code}[{M}_GEN_ANNZ][3] = {{\n")
        f.write(",\n".join(f"  {{{e[2]}, {e[3]}, {e[4]}}}" for e in ents))
        f.write("\n};\n/* per non-zero of P (upper triangle, CSC order): row, column */\n")
        f.write(f"static const unsigned short {prc}[{M}_GEN_PNNZ][2] = {{\n")
        f.write(",\n".join(f"  {{{r}, {c}}}" for r, c in pents))
        f.write("\n};\n")
        for s in range(slots):
            f.write(f'#include "{ws}{s}_workspace.h"\n')
        f.write(f"#define {M}_GEN_SOLVERS {{ " +
                ", ".join(f"&{ws}{s}_solver" for s in range(slots)) + " }\n")
        f.write("#endif\n")
    os.replace(os.path.join(out, name + ".tmp"), os.path.join(out, name))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--horizon", type=int, default=40)
    ap.add_argument("--slots", type=int, default=4)
    a = ap.parse_args(argv)
    try:
        import osqp  # noqa: F401
    except ImportError:
        print("mpc_codegen: the osqp package is missing (bash tools/deps.sh)", file=sys.stderr)
        return 2
    os.makedirs(a.out, exist_ok=True)
    # brake+steer's family first: zmp_mpc_layout.h, written last, is the
    # build's stamp for both
    generate(a.out, a.horizon, a.slots, brake=True, seed=2, with_src=False)
    generate(a.out, a.horizon, a.slots, brake=False, seed=1, with_src=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
