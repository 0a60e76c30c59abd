"""zmp-plant --plant mb: the multibody Vanagon behind the same interface as
the linear plant, so the loop over vcan can run against a vehicle the
library did not model."""
import argparse
from pathlib import Path

import pytest

from zmptools import plant
from zmptools.dbc import Codec

ROOT = Path(__file__).resolve().parents[2]


def scenario(vehicle):
    ap = argparse.ArgumentParser()
    plant.add_scenario_args(ap)
    return plant.Scenario.from_args(ap.parse_args(["--vehicle", str(ROOT / vehicle)]), Codec())


def test_both_plants_answer_a_steady_steer_alike():
    scn = scenario("vehicles/vw-vanagon.ini")
    out = {}
    for kind in ("linear", "mb"):
        p = plant.make_plant(scn, kind)
        for _ in range(50):          # 0.5 s of -0.02 rad road-wheel angle
            p.step(-0.02)
        out[kind] = (p.yzmp_now(-0.02), p.imu(-0.02))
    (y_lin, (r_lin, _, ay_lin)), (y_mb, (r_mb, _, ay_mb)) = out["linear"], out["mb"]
    # same direction, same order: the bridge's roll model is the Vanagon's
    assert y_lin * y_mb > 0 and r_lin * r_mb > 0 and ay_lin * ay_mb > 0
    assert abs(r_mb - r_lin) < 0.2 * abs(r_lin)
    assert abs(ay_mb - ay_lin) < 0.2 * abs(ay_lin)
    # the linear model is the more conservative one (docs/validation.md)
    assert abs(y_lin) > abs(y_mb)


def test_unknown_plant_is_refused():
    with pytest.raises(ValueError):
        plant.make_plant(scenario("vehicles/gmc2500-1989.ini"), "carsim")
