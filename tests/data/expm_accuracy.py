"""Relative error of libzmp's A_p = e^{AT} and B_p (Van Loan) against a
50-digit reference, over U = 5..45 m/s and T = 0..2 s, roll and tire-lag
models; scipy.linalg.expm is measured beside it.  Reads the output of
tests/data/dump_preview (see `make accuracy`).  Error of a matrix: max abs
difference over max abs entry."""
import sys

import numpy as np
import scipy.linalg as sla

sys.path.insert(0, __file__.rsplit("/", 1)[0])
import gen_reference as ref  # noqa: E402


def rel(x, r):
    return np.max(np.abs(x - r)) / max(np.max(np.abs(r)), 1e-300)


def main(path):
    ours = {0: (0.0, None), 1: (0.0, None)}
    scipy_worst = {0: 0.0, 1: 0.0}
    for line in open(path):
        f = line.split()
        kind, U, T = int(f[0]), float(f[1]), float(f[2])
        vals = np.array([float(x) for x in f[3:]])
        A, B = ref.roll_ab(ref.GMC, U) if kind == 0 else ref.lag_ab(ref.GMC, U)
        n = A.shape[0]
        Ap, Bp = ref.vanloan(A, B, T)
        Ap, Bp = np.asarray(Ap, float), np.asarray(Bp, float)
        e = max(rel(vals[:n * n].reshape(n, n), Ap), rel(vals[n * n:].reshape(n, 2), Bp))
        if e > ours[kind][0]:
            ours[kind] = (e, (U, T))
        X = sla.expm(ref._block(A, B, T))
        scipy_worst[kind] = max(scipy_worst[kind], rel(X[:n, :n], Ap), rel(X[:n, n:], Bp))
    for kind, name in ((0, "roll"), (1, "tire lag")):
        e, (U, T) = ours[kind]
        print(f"{name:8s}: libzmp worst {e:.2e} (U={U:g} m/s, T={T:g} s); "
              f"scipy.linalg.expm worst {scipy_worst[kind]:.2e}; goal 1e-12")
    return 0 if max(ours[0][0], ours[1][0]) <= 1e-12 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
