"""zmp-plot draws a run CSV (here from a library simulation, no bus)."""
import math

from zmptools import lib as z
from zmptools import plot
from zmptools.plant import COLUMNS, Run


def library_run(strategy):
    v = z.load_vehicle()
    p = z.make_profile(z.PROFILE_EVASIVE)
    samples, _ = z.simulate(v, z.sim_config(dt=0.01, profile=p, strategy=strategy, preview=0.4))
    r = Run()
    for s in samples:
        x = s["x"]
        row = {c: 0.0 for c in COLUMNS}
        row.update(t_s=s["t"], driver_rad=z.profile_eval(p, s["t"]), steer_rad=s["steer"],
                   yzmp_plant=s["yzmp_now"], yzmp_now=s["yzmp_now"],
                   yzmp_preview=s["yzmp_preview"], state=2 if s["active"] else 0,
                   horizon_s=0.4, corr_applied=s["active"], V=x[z.X_V], r=x[z.X_R],
                   phidot=x[z.X_PHIDOT], phi=x[z.X_PHI])
        r.rows.append(row)
    return r


def test_plot_writes_a_png_of_two_runs(tmp_path):
    a, b = library_run(z.STRATEGY_RETURN), library_run(z.STRATEGY_NONE)
    assert a.peak() < 1.0 < b.peak()
    pa, pb = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_csv(str(pa))
    b.write_csv(str(pb))
    back = plot.read_run(str(pa))
    assert math.isclose(max(back["yzmp_plant"]), a.peak(), rel_tol=1e-5)
    out = tmp_path / "fig.png"
    assert plot.main([str(pa), str(pb), "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert out.stat().st_size > 20000
