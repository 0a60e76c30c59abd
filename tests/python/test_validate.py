"""The linear roll model (libzmp) against CommonRoad's multibody model.

Tolerances are the measured agreement plus margin; docs/validation.md gives
the measurements and why the margins are what they are.  Runtime ~15 s (multibody minimum-preview searches dominate).
"""
import math

import pytest

pytest.importorskip("vehiclemodels")

from zmptools import bridge, lib as z, mb  # noqa: E402
from zmptools.validate import settings  # noqa: E402
from zmptools.validate.defaults import defaults_grid  # noqa: E402
from zmptools.validate.linear import LinearSearch  # noqa: E402
from zmptools.validate.maneuver import Maneuver  # noqa: E402
from zmptools.validate.mb_search import mb_min_preview  # noqa: E402
from zmptools.validate.multibody import MbRunner  # noqa: E402
from zmptools.validate.table import compare  # noqa: E402

from conftest import ROOT  # noqa: E402

VANAGON = ROOT / "vehicles" / "vw-vanagon.ini"

# Manoeuvres on which both models lift a wheel (bank 0, 26.8 m/s).
LIFT_SET = [
    Maneuver("evasive", 2.0, 0.6),
    Maneuver("evasive", 3.0, 0.3),
    Maneuver("evasive", 3.0, 1.2),
    Maneuver("evasive", 4.0, 0.6),
    Maneuver("fishhook", 3.0, 0.7),
    Maneuver("sine-dwell", 3.0, 0.7),
]
# Multibody lift time minus linear lift time: measured +0.004 .. +0.146 s.
LIFT_LAG_MAX = 0.20


@pytest.fixture(scope="module")
def vehicle():
    return z.load_vehicle(VANAGON)


@pytest.fixture(scope="module")
def runner(vehicle):
    return MbRunner(vehicle)


def test_vehicle_file_is_the_bridge_output():
    p = bridge.load_params(3)
    assert VANAGON.read_text() == bridge.to_ini(p, 3), "regenerate: python -m zmptools.bridge"


def test_bridge_cornering_stiffness_is_magic_formula_slope_at_static_load(vehicle):
    p = bridge.load_params(3)
    import vehiclemodels.utils.tire_model as tm
    ff, fr = bridge.static_axle_loads(p)
    eps = 1e-6
    for c, axle in ((vehicle.c_f, ff), (vehicle.c_r, fr)):
        slope = 2 * tm.formula_lateral(eps, 0.0, axle / 2, p.tire)[0] / eps
        assert c < 0
        assert c == pytest.approx(slope, rel=1e-5)


def test_static_loads_and_straight_running(runner):
    veh = runner.vehicle()
    p = runner.params
    ff, fr = bridge.static_axle_loads(p)
    fz = veh.fz_static
    # Settled loads carry the weight (front/rear split as the bridge assumes
    # to 1 %, the sides differ by the camber-offset limit cycle, see note).
    assert sum(fz) == pytest.approx(ff + fr, rel=1e-3)
    assert fz[0] + fz[1] == pytest.approx(ff, rel=0.01)
    assert abs(veh.yzmp()) < 0.06


def test_state_map_and_steady_turn_agree(runner, vehicle):
    """1 deg road-wheel steady turn (0.45 g): the bridge's cornering and roll
    stiffness give the multibody yaw rate and roll angle to within 5 %."""
    steer = math.radians(1.0)
    prof = z.make_profile(z.PROFILE_EVASIVE, steer, 0.5)
    cfg = z.sim_config(speed=settings.SPEED, bank=0.0, dt=settings.DT, profile=prof,
                       strategy=z.STRATEGY_NONE, duration=4.0)
    samples, _ = z.simulate(vehicle, cfg)
    xl = samples[-1]["x"]
    veh = runner.vehicle()
    for s in samples[:-1]:
        veh.step(z.profile_eval(prof, s["t"] + settings.DT))
    xm = veh.linear_state()
    for i in (z.X_R, z.X_PHI):
        assert xm[i] == pytest.approx(xl[i], rel=0.05)
    assert math.copysign(1, xm[z.X_V]) == math.copysign(1, xl[z.X_V])
    # yZMP: same sign; the multibody load centre is smaller by about
    # h_cg/h_sr (Eq. 2 uses h_sr for the whole mass): measured 0.93.
    ratio = veh.yzmp() / samples[-1]["yzmp_now"]
    assert 0.88 < ratio < 0.98


@pytest.mark.parametrize("m", LIFT_SET, ids=lambda m: m.label)
def test_lift_time_within_tolerance_and_linear_is_more_conservative(runner, vehicle, m):
    row = compare(vehicle, runner, m, with_preview=False)
    assert row["lin_t_lift"] > 0 and row["mb_t_lift"] > 0
    # The linear model predicts lift first (more conservative) ...
    assert 0.0 <= row["dt_lift"] <= LIFT_LAG_MAX
    # ... and at the multibody lift instant its yZMP is past the threshold
    # while the multibody load centre is still inside it.
    assert abs(row["lin_yzmp_at_mb_lift"]) >= 1.0 > abs(row["mb_yzmp_at_lift"])
    assert row["steer_clipped_steps"] == 0


def test_steering_rate_limit_is_reported(runner, vehicle):
    # 8 deg at 1.2 Hz asks for A pi f = 0.53 rad/s; the set allows 0.4.
    m = Maneuver("evasive", 8.0, 1.2)
    prof = m.profile(runner.params.steering.v_max)
    r = runner.run(prof, stop_at_lift=True, record=False)
    assert r.steer_stats["clipped"] > 0
    assert r.steer_stats["max_rate_asked"] == pytest.approx(
        math.radians(8.0) * math.pi * 1.2, rel=0.01)
    free = MbRunner(vehicle, rate_limit=False).run(prof, stop_at_lift=True,
                                                            record=False)
    assert free.steer_stats["clipped"] == 0
    assert free.t_lift < r.t_lift


def min_previews_at_3_deg(runner, vehicle, frequency):
    """The linear and the multibody minimum preview of the 3 deg evasive
    manoeuvre at this frequency, both found."""
    lin = LinearSearch(vehicle).cell(math.radians(3.0), frequency)
    mbr = mb_min_preview(runner, math.radians(3.0), frequency, runner.params.steering.v_max)
    assert lin["status"] == mbr["status"] == "found"
    return lin, mbr


def test_min_preview_low_frequency_linear_asks_more(runner, vehicle):
    """Below ~1 Hz the linear analysis asks for more preview than the
    multibody model needs (measured 0.31 vs 0.26 s at 3 deg 0.3 Hz)."""
    lin, mbr = min_previews_at_3_deg(runner, vehicle, 0.3)
    assert mbr["min_preview"] < lin["min_preview"] <= mbr["min_preview"] + 0.10


def test_min_preview_high_frequency_multibody_asks_more(runner, vehicle):
    """At 1.2 Hz the order turns, as with CarSim in the paper (measured
    0.12 linear vs 0.14 s multibody at 3 deg)."""
    lin, mbr = min_previews_at_3_deg(runner, vehicle, 1.2)
    assert lin["min_preview"] < mbr["min_preview"] <= lin["min_preview"] + 0.10
    # The tire-lag variant (sigma = |C|/K_ras from the bridge) closes the gap
    # there: measured 0.16 s.
    lag = LinearSearch(vehicle, kind=z.MODEL_ROLL_LAG).cell(math.radians(3.0), 1.2)
    assert lag["status"] == "found"
    assert mbr["min_preview"] <= lag["min_preview"] <= mbr["min_preview"] + 0.05


def test_min_preview_prevents_multibody_lift(runner, vehicle):
    prof = Maneuver("evasive", 3.0, 0.3).profile(0.4)
    mbr = mb_min_preview(runner, math.radians(3.0), 0.3, 0.4)
    ok = runner.run(prof, z.STRATEGY_RETURN, mbr["min_preview"], record=False)
    short = runner.run(prof, z.STRATEGY_RETURN, mbr["min_preview"] - 0.01, record=False)
    assert ok.t_lift < 0 and ok.t_trigger > 0 and ok.min_load_fraction >= mb.LIFT_FRACTION
    assert short.t_lift > 0


def test_multibody_plant_interface():
    plant = mb.MultibodyPlant(None, speed=26.8, dt=0.01)
    out = plant.step(math.radians(1.0))
    assert set(out) >= {"state", "yaw_rate", "roll_rate", "lat_accel", "roll", "yzmp_now"}
    assert len(plant.x) == 6
    r, p, ay = plant.imu(0.0)
    assert r == out["yaw_rate"] and ay == out["lat_accel"]
    assert math.isfinite(plant.yzmp_now(0.0))


def test_bank_emulation_matches_the_linear_bank_input(vehicle):
    """8 deg bank, no steering, both from rest on the flat at t = 0: the
    road-plane gravity the multibody model gets gives the linear model's
    steady roll (measured 0.0154 vs 0.0153 rad) and yZMP (0.148 vs 0.157)."""
    bank = math.radians(8.0)
    prof = z.make_profile(z.PROFILE_NONE, 0.0, 0.5)
    cfg = z.sim_config(speed=settings.SPEED, bank=bank, dt=settings.DT, profile=prof,
                       strategy=z.STRATEGY_NONE, duration=3.0)
    samples, _ = z.simulate(vehicle, cfg)
    veh = mb.MultibodyVehicle(speed=settings.SPEED, dt=settings.DT, bank=bank)
    for _ in samples[:-1]:
        veh.step(0.0)
    xl, xm = samples[-1]["x"], veh.linear_state()
    assert xm[z.X_PHI] == pytest.approx(xl[z.X_PHI], rel=0.05)
    assert xm[z.X_R] == pytest.approx(xl[z.X_R], rel=0.2)
    assert veh.yzmp() == pytest.approx(samples[-1]["yzmp_now"], rel=0.10)


def test_mpc_prevents_lift_on_the_multibody_model(runner, vehicle):
    """The MPC's decisions, made on the linear model from the multibody
    state, keep every multibody tire loaded where the driver alone lifts one
    (docs/validation.md: the MPC)."""
    m = Maneuver("evasive", 3.0, 0.6)
    prof = m.profile(runner.params.steering.v_max)
    alone = runner.run(prof, stop_at_lift=True, record=False)
    assert alone.t_lift > 0
    mpc = MbRunner(vehicle, mpc_kw={"y_max": 0.9,
                                              "max_rate": runner.params.steering.v_max})
    res = mpc.run(prof, z.STRATEGY_MPC, 0.34, duration=alone.t_lift + 1.0, record=False)
    assert res.t_lift < 0 and res.min_load_fraction > 0.1
    assert res.t_trigger > 0 and res.fallbacks == 0
    assert 0 < res.dev_peak < math.radians(3.0)


def test_brake_steer_prevents_lift_on_the_multibody_model(runner, vehicle):
    """brake+steer's decisions (the MPC with the brake force, made on the
    linear model from the multibody state, the brake on the multibody wheel,
    the MPC's model at the braked vehicle's speed) keep every multibody tire
    loaded where the driver alone lifts one; with the brake made cheap (rho_b
    0.1) it brakes harder, loses more speed and keeps less margin
    (docs/validation.md: brake+steer)."""
    from zmptools.validate.mpc import mpc_kw
    m = Maneuver("evasive", 3.0, 0.6)
    prof = m.profile(runner.params.steering.v_max)
    alone = runner.run(prof, stop_at_lift=True, record=False)
    res = {}
    for rho_b in (None, 0.1):
        r = MbRunner(vehicle)
        r.mpc_kw = mpc_kw(vehicle, r, 0.9, True, rho_b)
        res[rho_b] = r.run(prof, z.STRATEGY_BRAKE_STEER, 0.34, duration=alone.t_lift + 1.0,
                           record=False)
        assert res[rho_b].t_lift < 0 and res[rho_b].fallbacks == 0
        assert 0 < res[rho_b].brake_peak <= z.brake_force_cap(vehicle) + 1.0
    assert res[None].min_load_fraction > 0.1
    assert res[0.1].brake_peak > 2 * res[None].brake_peak
    assert res[0.1].speed_lost > res[None].speed_lost + 0.5
    assert mb.LIFT_FRACTION < res[0.1].min_load_fraction < res[None].min_load_fraction


def test_zmpd_defaults_keep_the_multibody_tires_loaded(runner, vehicle):
    """zmpd's shipped horizon and y_max, with its guard, on the two cells of
    the validated grid with the least margin (docs/validation.md: zmpd's
    shipped settings): no lift, and the margin measured there."""
    import re
    ini = (ROOT / "daemon" / "zmpd.ini").read_text()
    assert float(re.search(r"^horizon\s*=\s*([0-9.]+)", ini, re.M).group(1)) == settings.ZMPD_HORIZON
    assert z.mpc_config().y_max == pytest.approx(settings.ZMPD_Y_MAX)
    r = MbRunner(vehicle)
    rows = defaults_grid(vehicle, r, [2.0], [0.2, 1.2])
    for row in rows:
        assert row["driver_lift"]
        assert not row["return_lift"] and not row["mpc_lift"]
        assert row["return_min_load"] > 0.08 and row["mpc_min_load"] > 0.08


def test_zmpd_brake_steer_defaults_on_the_cell_with_the_least_margin(runner, vehicle):
    """zmpd's shipped settings with strategy brake+steer (y_max 0.9, the
    library's rho_brake) on 8 deg, 0.6 Hz, where its margin is the smallest
    of the grid (docs/validation.md: 13.0 % of static): no lift, it brakes."""
    rows = defaults_grid(vehicle, MbRunner(vehicle), [8.0], [0.6], brake_steer=True)
    assert rows[0]["driver_lift"] and not rows[0]["bs_lift"]
    assert rows[0]["bs_min_load"] > 0.1 and rows[0]["bs_brake_peak"] > 0


def test_script_compare_through_the_command_line(capsys):
    """zmp-validate --script: the fishhook script on both models, through
    main() (the split into modules once broke its import): the driver alone
    lifts a wheel on both, the script's guard prevents it on both."""
    import json
    from zmptools.validate import main
    assert main(["--vehicle", str(VANAGON), "--script", str(ROOT / "scenarios" / "fishhook.toml"),
                 "--format", "json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["script"] == "fishhook"
    assert r["uncorrected"]["lin_t_lift"] >= 0 and r["uncorrected"]["mb_t_lift"] >= 0
    assert r["corrected"]["lin_t_lift"] < 0 and r["corrected"]["mb_t_lift"] < 0
    assert r["corrected"]["mb_min_load"] > mb.LIFT_FRACTION


def test_mpc_script_on_both_models(tmp_path, capsys):
    """zmp-validate --script with a script's MPC (strategy mpc, its y_max):
    the multibody vehicle decides with the script's MPC every step, its model
    following the speed, and keeps its tires loaded where the driver alone
    lifts one."""
    import json
    from zmptools.validate import main
    text = (ROOT / "scenarios" / "fishhook.toml").read_text()
    text = text[:text.index("[guard]")] + '[guard]\nstrategy = "mpc"\npreview_s = 0.4\n' \
        'y_max = 0.8\n\n' + text[text.index("[[segment]]"):]
    p = tmp_path / "fishhook-mpc.toml"
    p.write_text(text)
    assert main(["--vehicle", str(VANAGON), "--script", str(p), "--format", "json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["uncorrected"]["mb_t_lift"] >= 0
    assert r["corrected"]["lin_peak"] < 0.8 + 0.01 and r["corrected"]["mb_t_lift"] < 0
    assert r["corrected"]["mb_min_load"] > mb.LIFT_FRACTION


def test_brake_steer_script_on_both_models(capsys):
    """zmp-validate --script of the shipped brake+steer script: the
    multibody vehicle decides with the script's brake+steer MPC (the brake
    on its wheel, the driver held at the take-over as the linear series
    holds it) and keeps its tires loaded where the driver alone lifts one."""
    import json
    from zmptools.validate import main
    assert main(["--vehicle", str(VANAGON), "--script",
                 str(ROOT / "scenarios" / "paper-case-brake-steer.toml"), "--format", "json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["uncorrected"]["mb_t_lift"] >= 0 and r["uncorrected"]["lin_t_lift"] >= 0
    assert r["corrected"]["lin_t_lift"] < 0 and r["corrected"]["mb_t_lift"] < 0
    assert r["corrected"]["mb_min_load"] > 0.1


def test_brake_on_both_models(vehicle, runner):
    """zmp-validate brake on one cell: the linear model's preview for
    braking, then the multibody vehicle braked by the same guard at it.  The
    request reaches the actuator's cap (0.9 x the static front wheel load of
    the linear vehicle file), the vehicle slows, and braking leaves more load
    on the lightest tire than the driver alone (docs/validation.md gives the
    grid: it does not keep it above the 2.5 % lift criterion)."""
    from zmptools.validate.brake import brake_guard, linear_min_preview
    prof = Maneuver("evasive", 2.0, 0.6).profile(runner.params.steering.v_max)
    st, t, peak, lost = linear_min_preview(vehicle, runner, prof)
    assert st == "found" and 0.0 < t < 0.5 and peak < settings.ACCEPT and lost > 1.0
    off = runner.run(prof, z.STRATEGY_NONE, 0.0, record=False)
    rb = runner.run(prof, preview=t, record=False, guard_cfg=brake_guard())
    v = vehicle
    cap = 0.9 * v.m * v.g * v.b / (2 * (v.a + v.b))
    assert 0.99 * cap < rb.brake_peak <= cap   # the first-order build-up, to the cap
    assert rb.speed_lost > 1.0 and off.speed_lost < 0.2   # the hold only lags in the turn
    assert rb.min_load_fraction > off.min_load_fraction
