"""Parameter bridge: the 3-DOF roll model's parameters from a CommonRoad
multibody parameter set (commonroad-vehicle-models, BSD), written as a
vehicle INI file with the derivation of every value beside it.

    python -m zmptools.bridge --vehicle-id 3 -o vehicles/vw-vanagon.ini

The derivations (docs/validation.md gives the reasoning):
  roll stiffness   per axle: suspension springs at +-T/2 (K_s T^2/2) plus the
                   auxiliary torsion stiffness (-K_ts, stored negative), in
                   series with the tires' vertical springs (K_zt T^2/2); the
                   two axles add.  The linear model's roll is the sprung
                   mass's roll relative to the ground, which is what the
                   multibody sprung roll angle measures.
  roll damping     the suspension dampers (K_sd T^2/2 per axle), seen through
                   the tire spring: the low-frequency limit of a Kelvin-Voigt
                   suspension in series with a spring, D (K_t/(K_s+K_t))^2.
  cornering        dF_y/dalpha at alpha = 0 of the model's Magic Formula
                   (pure slip, zero camber) is B*C*D = K_y = p_ky1 * F_z, at
                   each wheel's static vertical load, summed per axle.
  relaxation       the multibody tires have none (forces follow slip at once);
                   the lateral compliance of the sprung/unsprung joint
                   (K_ras) gives the same first-order lag with sigma = |C|/K_ras
                   (the joint damper K_rad is ignored).  Only the tire-lag
                   model variant uses sigma (the validation's panel (c)).
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Any, Sequence

from . import cli

G = 9.81  # the multibody model's own constant (vehicle_dynamics_mb)

NAMES = {1: "Ford Escort", 2: "BMW 320i", 3: "VW Vanagon", 4: "semi-trailer truck"}


def load_params(vehicle_id: int = 3) -> Any:
    """A CommonRoad parameter set (1 Ford Escort, 2 BMW 320i, 3 VW Vanagon)."""
    from vehiclemodels.vehicle_parameters import setup_vehicle_parameters
    return setup_vehicle_parameters(vehicle_id=vehicle_id)


def static_axle_loads(p: Any) -> tuple[float, float]:
    """Static vertical load of each axle, N: the equilibrium init_mb() starts
    the tires in (sprung mass split by a/b, unsprung mass on its axle)."""
    f = p.m_s * G * p.b / (p.a + p.b) + p.m_uf * G
    r = p.m_s * G * p.a / (p.a + p.b) + p.m_ur * G
    return f, r


def mean_track(p: Any) -> float:
    """Track the normalisation uses: front and rear tracks weighted by the
    static axle loads, so that the lateral centre of the vertical loads reaches
    exactly +-T/2 when one side carries all of it."""
    ff, fr = static_axle_loads(p)
    return float((ff * p.T_f + fr * p.T_r) / (ff + fr))


@dataclass
class Derived:
    key: str
    value: float
    unit: str
    how: str


def derive(p: Any, name: str) -> list[Derived]:
    ff, fr = static_axle_loads(p)
    # Cornering stiffness: K_y = p_ky1 F_z is linear in F_z, so the axle sum
    # is p_ky1 times the axle load (negative: the paper's sign convention).
    c_f = p.tire.p_ky1 * ff
    c_r = p.tire.p_ky1 * fr
    # Roll stiffness and damping per axle, suspension in series with tires.
    ks_f = p.K_sf * p.T_f ** 2 / 2 - p.K_tsf
    ks_r = p.K_sr * p.T_r ** 2 / 2 - p.K_tsr
    kt_f = p.K_zt * p.T_f ** 2 / 2
    kt_r = p.K_zt * p.T_r ** 2 / 2
    k_phi = ks_f * kt_f / (ks_f + kt_f) + ks_r * kt_r / (ks_r + kt_r)
    ds_f = p.K_sdf * p.T_f ** 2 / 2
    ds_r = p.K_sdr * p.T_r ** 2 / 2
    d_phi = ds_f * (kt_f / (ks_f + kt_f)) ** 2 + ds_r * (kt_r / (ks_r + kt_r)) ** 2
    h_ra = 0.5 * (p.h_raf + p.h_rar)
    t = mean_track(p)
    return [
        Derived("m", p.m, "kg", "MASS, total mass"),
        Derived("m_s", p.m_s, "kg", "SMASS, sprung mass (m - m_s = both unsprung axles)"),
        Derived("a", p.a, "m", "LENA, sprung CG to front axle: the multibody yaw "
                "equation's reference point (total CG is %.3f m)"
                % ((p.m_s * p.a + p.m_ur * (p.a + p.b)) / p.m)),
        Derived("b", p.b, "m", "LENB, sprung CG to rear axle"),
        Derived("h", p.h_s, "m", "HS, sprung CG height: the library reads h - h_sr as the "
                "roll-centre height (HCG, the total-mass CG, is %.3f m)" % p.h_cg),
        Derived("h_sr", p.h_s - h_ra, "m", "HS - (HRAF+HRAR)/2: sprung CG above the roll "
                "axis, which the set puts on the ground (HRAF = HRAR = %g)" % h_ra),
        Derived("T_r", t, "m", "TRWF %.4f and TRWB %.4f weighted by the static axle "
                "loads %.0f / %.0f N" % (p.T_f, p.T_r, ff, fr)),
        Derived("I_xx", p.I_Phi_s, "kg m^2", "IXS, sprung-mass roll inertia about its CG"),
        Derived("I_yy", p.I_y_s, "kg m^2", "IYS, sprung-mass pitch inertia"),
        Derived("I_zz", p.I_z, "kg m^2", "IZZ, yaw inertia"),
        Derived("I_xz", p.I_xz_s, "kg m^2", "IXZ"),
        Derived("C_zf", c_f, "N/rad", "p_ky1 (%g) * static front axle load %.1f N: "
                "B*C*D of the Magic Formula at alpha = 0, summed over 2 wheels"
                % (p.tire.p_ky1, ff)),
        Derived("C_zr", c_r, "N/rad", "p_ky1 * static rear axle load %.1f N" % fr),
        Derived("K_phi", k_phi, "N m/rad", "per axle (K_s T^2/2 - K_ts) in series with "
                "K_zt T^2/2: front %.0f||%.0f, rear %.0f||%.0f" % (ks_f, kt_f, ks_r, kt_r)),
        Derived("D_phi", d_phi, "N m s/rad", "per axle K_sd T^2/2 (%.0f, %.0f) times "
                "(K_t/(K_s+K_t))^2 of the tire in series" % (ds_f, ds_r)),
        Derived("g", G, "m/s^2", "the multibody model's constant"),
        Derived("sigma_f", abs(c_f) / p.K_ras, "m", "ASSUMPTION: |C_zf| / KRAS, the lateral "
                "compliance of the body/axle joint (the tires have no relaxation)"),
        Derived("sigma_r", abs(c_r) / p.K_ras, "m", "ASSUMPTION: |C_zr| / KRAS"),
    ]


def to_ini(p: Any, vehicle_id: int) -> str:
    name = NAMES.get(vehicle_id, "CommonRoad vehicle %d" % vehicle_id)
    rows = derive(p, name)
    out = [
        "; %s: the 3-DOF roll model of CommonRoad's parameters_vehicle%d" % (name, vehicle_id),
        "; (commonroad-vehicle-models, BSD; DOT-derived), made by",
        ";   python -m zmptools.bridge --vehicle-id %d" % vehicle_id,
        "; Do not edit by hand: regenerate.  Capitals name the CommonRoad fields.",
        "; The derivations are explained in docs/validation.md.  Units SI;",
        "; cornering stiffness negative (F_y = C alpha, the paper's sign).",
        "",
        "[vehicle]",
        "name    = %s (CommonRoad %d)" % (name, vehicle_id),
    ]
    for d in rows:
        out.append("%-7s = %-12s ; %s, %s" % (d.key, "%.6g" % d.value, d.unit, d.how))
    return "\n".join(out) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    return cli.guard("zmp-bridge", _main, argv)


def _main(argv: Sequence[str] | None) -> int:
    ap = cli.Parser(
        prog="zmp-bridge",
        description="Write a roll-model vehicle INI from a CommonRoad parameter set.",
        epilog="example: python -m zmptools.bridge --vehicle-id 3 -o vehicles/vw-vanagon.ini")
    ap.add_argument("--vehicle-id", type=int, default=3, choices=(1, 2, 3),
                    help="1 Ford Escort, 2 BMW 320i, 3 VW Vanagon (default)")
    ap.add_argument("-o", "--output", default="-", type=cli.output_path,
                    help="INI file to write (- = stdout)")
    args = ap.parse_args(argv)
    text = to_ini(load_params(args.vehicle_id), args.vehicle_id)
    if args.output == "-":
        sys.stdout.write(text)
    else:
        with open(args.output, "w") as f:
            f.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
