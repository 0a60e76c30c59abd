"""The ctypes binding against the C library itself: struct layouts compiled
from the headers, and the model the tools share with zmpd."""
import ctypes
import math
import shutil
import subprocess

import pytest

from conftest import ROOT
from zmptools import lib as z

STRUCTS = {
    "zmp_error": z.Error, "zmp_vehicle": z.Vehicle, "zmp_model": z.Model,
    "zmp_rows": z.Rows, "zmp_profile": z.Profile, "zmp_guard_config": z.GuardConfig,
    "zmp_guard": z.Guard, "zmp_guard_out": z.GuardOut, "zmp_scenario": z.Scenario,
    "zmp_sim_sample": z.SimSample, "zmp_sim_config": z.SimConfig,
    "zmp_sim_summary": z.SimSummary, "zmp_mpc_config": z.MpcConfig,
    "zmp_mpc_result": z.MpcResult, "zmp_input": z.Input,
    "zmp_series_config": z.SeriesConfig, "zmp_search_config": z.SearchConfig,
    "zmp_search_result": z.SearchResult, "zmp_brake_request": z.BrakeRequest,
    "zmp_guard_input": z.GuardInput, "zmp_table_config": z.TableConfig, "zmp_grid": z.Grid,
}
# offsetof checks of the fields most likely to drift
OFFSETS = [("zmp_model", "half_track"), ("zmp_model", "speed"),
           ("zmp_sim_config", "correction_duration"), ("zmp_sim_config", "driver"),
           ("zmp_guard", "t_trigger"),
           ("zmp_sim_sample", "x"), ("zmp_vehicle", "sigma_r"), ("zmp_error", "message"),
           ("zmp_guard", "from"), ("zmp_guard", "brake_blocked"),
           ("zmp_guard_config", "brake_duration"), ("zmp_guard", "mpc_brake_t0"),
           ("zmp_mpc_config", "brake_rate"), ("zmp_mpc_result", "force"),
           ("zmp_guard_input", "brake_now"), ("zmp_table_config", "yaw_moment")]   # a Python keyword: the binding spells it from_


@pytest.fixture(scope="module")
def c_layout(tmp_path_factory):
    cc = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if cc is None:
        pytest.skip("no C compiler to check the struct layouts against")
    d = tmp_path_factory.mktemp("layout")
    src = d / "layout.c"
    lines = ['#include <stdio.h>', '#include <stddef.h>', '#include "zmp.h"', 'int main(void) {']
    for n in STRUCTS:
        lines.append(f'printf("{n} %zu\\n", sizeof({n}));')
    for s, f in OFFSETS:
        lines.append(f'printf("{s}.{f} %zu\\n", offsetof({s}, {f}));')
    lines.append("return 0; }")
    src.write_text("\n".join(lines))
    exe = d / "layout"
    subprocess.run([cc, "-std=c11", f"-I{ROOT / 'lib' / 'include'}", "-o", str(exe), str(src)], check=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    return dict(l.split() for l in out.splitlines())


@pytest.mark.parametrize("name", sorted(STRUCTS))
def test_struct_sizes_match_the_headers(c_layout, name):
    assert ctypes.sizeof(STRUCTS[name]) == int(c_layout[name])


@pytest.mark.parametrize("struct,field", OFFSETS)
def test_field_offsets_match_the_headers(c_layout, struct, field):
    py = getattr(STRUCTS[struct], "from_" if field == "from" else field).offset
    assert py == int(c_layout[f"{struct}.{field}"])


def test_vehicle_loads_with_its_values():
    v = z.load_vehicle()
    assert v.t_r == pytest.approx(1.615)
    assert v.c_f < 0 and v.m > v.m_s


def test_bad_vehicle_file_reports_file_line_and_key(tmp_path):
    p = tmp_path / "bad.ini"
    text = (ROOT / "vehicles" / "gmc2500-1989.ini").read_text()
    p.write_text(text.replace("h       = 1.234", "h       = banana"))
    with pytest.raises(z.ZmpError) as e:
        z.load_vehicle(p)
    assert "bad.ini:" in str(e.value) and "h" in str(e.value)
    assert e.value.status == 7  # ZMP_E_NOT_NUMBER


def test_plant_stepping_reproduces_zmp_simulate():
    """The plant the tools step tick by tick is the library's simulation."""
    v = z.load_vehicle()
    p = z.make_profile(z.PROFILE_EVASIVE)
    dt, bank = 0.01, math.radians(8)
    samples, summ = z.simulate(v, z.sim_config(dt=dt, bank=bank, profile=p,
                                               strategy=z.STRATEGY_NONE))
    plant = z.Plant(v, 26.8, dt, bank)
    for s in samples:
        steer = z.profile_eval(p, s["t"])
        assert steer == pytest.approx(s["steer"], abs=1e-15)
        assert plant.yzmp_now(steer) == pytest.approx(s["yzmp_now"], abs=1e-12)
        plant.step(steer)
    assert summ.peak_now > 1.0  # the paper's case lifts a wheel uncorrected


def test_correction_in_the_library_prevents_lift():
    v = z.load_vehicle()
    p = z.make_profile(z.PROFILE_EVASIVE)
    _, s = z.simulate(v, z.sim_config(profile=p, strategy=z.STRATEGY_RETURN, preview=0.4))
    assert s.t_trigger > 0 and s.peak_now < 1.0


def test_lat_accel_is_specific_force():
    """The accelerometer reads Vdot + U r - g (phi + phi_t): gravity in it."""
    v = z.load_vehicle()
    dt, bank, U = 0.001, math.radians(8), 26.8
    p = z.make_profile(z.PROFILE_EVASIVE)
    samples, _ = z.simulate(v, z.sim_config(dt=dt, bank=bank, profile=p,
                                            strategy=z.STRATEGY_NONE, duration=1.5))
    m = z.build_model(v, U)
    for k in range(100, 1400, 97):
        x = samples[k]["x"]
        vdot = (samples[k + 1]["x"][z.X_V] - samples[k - 1]["x"][z.X_V]) / (2 * dt)
        ay = z.lat_accel(m, x, (samples[k]["steer"], bank))
        f_y = vdot + U * x[z.X_R] - v.g * (x[z.X_PHI] + bank)
        assert ay == pytest.approx(f_y, abs=0.02)
    # Straight on the bank in trim the tires hold the vehicle (a_Gy = 0):
    # the accelerometer reads gravity's share along its rolled y axis.
    x, d = z.trim(m, bank)
    assert z.lat_accel(m, x, (d, bank)) == pytest.approx(-v.g * (x[z.X_PHI] + bank), abs=1e-9)


def test_guard_binding_triggers_on_threshold():
    c = z.GuardLogic.default_config()
    g = z.GuardLogic(c)
    assert g.step(0.0, 0.5, 0.0).active == 0
    out = g.step(0.01, -1.05, -0.1)
    assert out.triggered == 1 and out.active == 1
    assert g.g.t_trigger == pytest.approx(0.01)


def test_brake_steer_through_the_binding():
    """brake+steer through lib.py's mirrors: a steady turn whose yZMP is
    above y_max, the steering held (no rate): the MPC brakes the wheel at +y
    for a positive threat, the request's moment is f T_r/2."""
    v = z.load_vehicle()
    m = z.build_model(v, 26.8)
    x1 = z.steady_state(m, 0.01, 0.0)
    y1 = z.rows_eval(z.preview_rows(m, 0.0), x1, (0.01, 0.0)) / m.half_track
    steer = 0.97 / y1 * 0.01                    # yZMP +0.97
    x = z.steady_state(m, steer, 0.0)
    xr = [x[z.X_V], x[z.X_R], x[z.X_PHIDOT], x[z.X_PHI]]
    cap = z.brake_force_cap(v)
    assert 8.0e3 < cap < 8.2e3
    cfg = z.mpc_config(brake=1, rho_brake=1e-3, brake_force_max=cap, brake_rate=cap / 0.12,
                       max_rate=1e-9)
    gc = z.GuardLogic.default_config()
    gc.strategy = z.STRATEGY_BRAKE_STEER
    g = z.GuardLogic(gc)
    g.attach_mpc(v, 26.8, cfg)
    try:
        f = 0.0
        for k in range(10):
            out = g.step_input(0.01 * k, 0.97, steer, steer, xr, 0.0, brake_now=f)
            assert out.active == 1
            r = g.brake(v, 0.01 * k)
            assert r.side == 1 and r.mz == pytest.approx(r.force * v.t_r / 2)
            assert r.force - f <= cap / 0.12 * 0.01 * (1 + 1e-9)
            f = r.side * r.force
        assert g.g.mpc_last.force == pytest.approx(f) and f > 0.5 * cap
    finally:
        g.release()
