"""ctypes binding to libzmp: the one vehicle model the tools share with zmpd.

The structs below mirror lib/include/zmp_core.h and zmp_analysis.h field for field;
tests/python/test_lib.py checks their sizes against what the library
computes.  Only what the tools use is bound.

The library is found, in order, at $ZMP_LIB, at build/lib/libzmp.so of the
source tree this package lives in, the copy a platform wheel bundles, then by
the system loader (an installed libzmp.so.0: the libzmp0 Debian package, or
`make install`).
"""
from __future__ import annotations

import ctypes
import ctypes.util
import math
import os
from pathlib import Path
from typing import Any, Sequence

from . import paths

NX = 6
NX_LAG = 8
NX_MAX = 8
NU = 2
NR_MAX = 6
ROW_LEN = NR_MAX + NU

X_Y, X_V, X_R, X_PHIDOT, X_PHI, X_PSI, X_FYF, X_FYR = range(8)
U_DELTA, U_BANK = 0, 1
NM = 4
Z_YAW_RATE, Z_ROLL_RATE, Z_LAT_ACCEL, Z_ROLL = range(NM)

MODEL_ROLL, MODEL_ROLL_LAG, MODEL_RIGID = 0, 1, 2
BP_EXACT, BP_SERIES, BP_EULER_SUM = 0, 1, 2
PROFILE_NONE, PROFILE_EVASIVE, PROFILE_FISHHOOK, PROFILE_SINE_DWELL = 0, 1, 2, 3
STRATEGY_NONE, STRATEGY_RETURN, STRATEGY_COUNTER, STRATEGY_MPC = 0, 1, 2, 4
STRATEGY_BRAKE, STRATEGY_BRAKE_STEER = 5, 6
GUARD_DRIVER, GUARD_RETURNING, GUARD_COUNTERING, GUARD_HOLD = 0, 1, 2, 3
GUARD_MPC, GUARD_BRAKING, GUARD_BRAKE_RELEASE = 4, 5, 6
INITIAL_ZERO, INITIAL_TRIM = 0, 1
SPEED_MIN = 1.0   # m/s, ZMP_SPEED_MIN: the model's floor (a braked run holds there)
MPC_SPEED_TOL = 0.05   # m/s: a simulation's MPC model follows the speed past this (lib/sim.c)

_D = ctypes.c_double
_I = ctypes.c_int


class ZmpError(Exception):
    """A libzmp call failed; status is the zmp_status code."""

    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status


class Error(ctypes.Structure):
    _fields_ = [("status", _I), ("line", _I), ("file", ctypes.c_char * 256),
                ("key", ctypes.c_char * 32), ("message", ctypes.c_char * 640)]


class Vehicle(ctypes.Structure):
    _fields_ = [("name", ctypes.c_char * 64)] + [
        (n, _D) for n in ("m", "m_s", "a", "b", "h", "h_sr", "t_r", "i_xx",
                          "i_yy", "i_zz", "i_xz", "i_yz", "c_f", "c_r",
                          "k_phi", "d_phi", "g", "sigma_f", "sigma_r")]


class Model(ctypes.Structure):
    _fields_ = [("kind", _I), ("nx", _I), ("speed", _D),
                ("A", (_D * NX_MAX) * NX_MAX), ("B", (_D * NU) * NX_MAX),
                ("c_acc", _D * NX_MAX), ("c_pos", _D * NX_MAX),
                ("d_pos", _D * NU), ("half_track", _D), ("g", _D)]


class Rows(ctypes.Structure):
    _fields_ = [("nx", _I), ("kx", _D * NX_MAX), ("ku", _D * NU),
                ("h_bank", _D)]


class Profile(ctypes.Structure):
    _fields_ = [("kind", _I), ("amplitude", _D), ("frequency", _D),
                ("offset", _D), ("start", _D), ("rate", _D), ("dwell", _D),
                ("hold", _D)]


class GuardConfig(ctypes.Structure):
    _fields_ = [("strategy", _I), ("threshold", _D), ("warn", _D),
                ("duration", _D), ("counter_amplitude", _D), ("rest", _D),
                ("latch", _I), ("brake_force_max", _D), ("brake_tau", _D),
                ("brake_duration", _D)]


class MpcConfig(ctypes.Structure):
    _fields_ = [("dt", _D), ("horizon", _I), ("y_max", _D), ("rho", _D),
                ("max_angle", _D), ("max_rate", _D), ("period", _D), ("max_iter", _I),
                ("brake", _I), ("rho_brake", _D), ("brake_force_max", _D), ("brake_rate", _D)]


class MpcResult(ctypes.Structure):
    _fields_ = [("delta", _D), ("status", _I), ("iterations", _I), ("y_driver", _D),
                ("y_plan", _D), ("prim_res", _D), ("dual_res", _D), ("force", _D)]


class Guard(ctypes.Structure):
    _fields_ = [("cfg", GuardConfig), ("state", _I), ("t0", _D), ("from_", _D),
                ("to", _D), ("side", _I), ("corrections", _I),
                ("t_trigger", _D), ("mpc", ctypes.c_void_p), ("mpc_delta", _D),
                ("t_solve", _D), ("mpc_last", MpcResult), ("brake_start", _D),
                ("brake_level0", _D), ("brake_t_rel", _D), ("brake_level_rel", _D),
                ("brake_blocked", _I), ("mpc_force", _D), ("mpc_brake_t0", _D)]


class BrakeRequest(ctypes.Structure):
    _fields_ = [("force", _D), ("side", _I), ("mz", _D), ("ax", _D)]


class GuardOut(ctypes.Structure):
    _fields_ = [("active", _I), ("warning", _I), ("triggered", _I),
                ("state", _I), ("infeasible", _I)]


class GuardInput(ctypes.Structure):
    _fields_ = [("yp", _D), ("steer_now", _D), ("driver", _D), ("xr", ctypes.POINTER(_D)),
                ("bank", _D), ("brake_now", _D)]


class Grid(ctypes.Structure):
    _fields_ = [("start", _D), ("step", _D), ("n", _I)]


class TableConfig(ctypes.Structure):
    _fields_ = [("kind", _I), ("speeds", Grid), ("horizons", Grid), ("dt", _D),
                ("yaw_moment", _I)]


class Scenario(ctypes.Structure):
    _fields_ = [("kind", _I), ("speed", _D), ("bank", _D), ("dt", _D),
                ("duration", _D), ("initial", _I)]


class SimSample(ctypes.Structure):
    _fields_ = [("t", _D), ("steer", _D), ("yzmp_now", _D),
                ("yzmp_preview", _D), ("state", _I), ("active", _I),
                ("x", ctypes.POINTER(_D)), ("speed", _D), ("brake_force", _D),
                ("brake_side", _I)]


class SimConfig(ctypes.Structure):
    _fields_ = [("scn", Scenario), ("driver", Profile), ("strategy", _I),
                ("preview", _D), ("threshold", _D),
                ("correction_duration", _D), ("mpc", ctypes.POINTER(MpcConfig)),
                ("mpc_hold_driver", _I), ("brake_force_max", _D), ("brake_tau", _D),
                ("brake_duration", _D)]


class SimSummary(ctypes.Structure):
    _fields_ = [("peak_now", _D), ("peak_pos", _D), ("peak_neg", _D),
                ("t_peak", _D), ("t_trigger", _D), ("t_lift", _D),
                ("samples", _I), ("dev_rms", _D), ("dev_peak", _D), ("t_override", _D),
                ("mpc_solves", _I), ("mpc_fallbacks", _I), ("mpc_iter_max", _I),
                ("speed_lost", _D), ("brake_peak", _D), ("t_brake", _D)]


class SearchConfig(ctypes.Structure):
    _fields_ = [("strategy", _I), ("accept", _D), ("threshold", _D),
                ("preview_step", _D), ("preview_max", _D), ("method", _I),
                ("profile", _I), ("correction_duration", _D)]


class SearchResult(ctypes.Structure):
    _fields_ = [("status", _I), ("min_preview", _D), ("peak_uncorrected", _D),
                ("peak_at_min_preview", _D), ("simulations", _I)]


SEARCH_STATUS = {0: "found", 1: "no-rollover", 2: "not-preventable"}


class Input(ctypes.Structure):
    _fields_ = [("steer", _D), ("speed", _D), ("bank", _D)]


class SeriesConfig(ctypes.Structure):
    _fields_ = [("kind", _I), ("dt", _D), ("initial", _I), ("preview", _D),
                ("guard", GuardConfig), ("mpc", ctypes.POINTER(MpcConfig)),
                ("mpc_hold_driver", _I)]


SIM_SINK = ctypes.CFUNCTYPE(_I, ctypes.c_void_p, ctypes.POINTER(SimSample))

_MAT = (_D * NX_MAX) * NX_MAX
_BMAT = (_D * NU) * NX_MAX


def repo_root() -> Path | None:
    """The source tree this package sits in (python/zmptools/..), if any."""
    return paths.repo_root()


def _find_library() -> str:
    env = os.environ.get("ZMP_LIB")
    if env:
        return env
    root = repo_root()
    if root is not None:
        cand = root / "build" / "lib" / "libzmp.so"
        if cand.exists():
            return str(cand)
    bundled = paths.bundled_library()
    if bundled:
        return bundled
    found = ctypes.util.find_library("zmp")
    if found:
        return found
    raise paths.MissingPiece("libzmp not found: install the libzmp0 package (apt install libzmp0), "
                             "`make install` it, or install zmptools from its platform wheel")


def default_vehicle_path() -> str:
    """The paper's truck: vehicles/gmc2500-1989.ini of the tree, the package or
    the system."""
    return paths.find_data("vehicles", "gmc2500-1989.ini", "pass --vehicle FILE")


_lib = None


def lib() -> ctypes.CDLL:
    """The loaded library with every bound prototype declared."""
    global _lib
    if _lib is not None:
        return _lib
    L = ctypes.CDLL(_find_library())
    P = ctypes.POINTER
    protos = {
        "zmp_strerror": (ctypes.c_char_p, [_I]),
        "zmp_vehicle_load": (_I, [ctypes.c_char_p, P(Vehicle), P(Error)]),
        "zmp_vehicle_ssf": (_D, [P(Vehicle)]),
        "zmp_model_build": (_I, [P(Vehicle), _I, _D, P(Model)]),
        "zmp_model_trim": (_I, [P(Model), _D, _D * NX_MAX, P(_D)]),
        "zmp_model_yaw_moment": (_I, [P(Vehicle), P(Model), P(Model)]),
        "zmp_discretize": (_I, [P(Model), _D, _MAT, _BMAT]),
        "zmp_preview_rows": (_I, [P(Model), _D, _I, P(Rows)]),
        "zmp_rows_eval": (_D, [P(Rows), P(_D), _D * NU]),
        "zmp_yzmp_now": (_I, [P(Model), P(_D), _D * NU, P(_D)]),
        "zmp_sensor_rows": (_I, [P(Model), _D, _D, (_D * NX_MAX) * NM,
                                 (_D * NU) * NM]),
        "zmp_profile_default": (None, [P(Profile), _I]),
        "zmp_profile_eval": (_D, [P(Profile), _D]),
        "zmp_profile_end": (_D, [P(Profile)]),
        "zmp_halfcos": (_D, [_D, _D, _D, _D, _D]),
        "zmp_strategy_name": (ctypes.c_char_p, [_I]),
        "zmp_strategy_parse": (_I, [ctypes.c_char_p, P(_I)]),
        "zmp_guard_config_default": (None, [P(GuardConfig)]),
        "zmp_guard_init": (_I, [P(Guard), P(GuardConfig)]),
        "zmp_guard_command": (_D, [P(Guard), _D, _D]),
        "zmp_guard_step": (_I, [P(Guard), _D, _D, _D, P(GuardOut)]),
        "zmp_guard_reset": (None, [P(Guard)]),
        "zmp_guard_brake": (_I, [P(Guard), P(Vehicle), _D, P(BrakeRequest)]),
        "zmp_brake_force_cap": (_I, [P(Vehicle), P(_D)]),
        "zmp_guard_step_input": (_I, [P(Guard), _D, P(GuardInput), P(GuardOut)]),
        "zmp_guard_attach_mpc": (_I, [P(Guard), ctypes.c_void_p]),
        "zmp_mpc_config_default": (None, [P(MpcConfig)]),
        "zmp_mpc_init": (_I, [ctypes.c_void_p, P(MpcConfig)]),
        "zmp_mpc_release": (None, [ctypes.c_void_p]),
        "zmp_mpc_set_vehicle": (_I, [ctypes.c_void_p, P(Vehicle), _I, _D]),
        "zmp_struct_size": (ctypes.c_size_t, [ctypes.c_char_p]),
        "zmp_scenario_default": (None, [P(Scenario)]),
        "zmp_sim_config_default": (None, [P(SimConfig)]),
        "zmp_simulate": (_I, [P(Vehicle), P(SimConfig), SIM_SINK, ctypes.c_void_p,
                              P(SimSummary)]),
        "zmp_series_config_default": (None, [P(SeriesConfig)]),
        "zmp_simulate_series": (_I, [P(Vehicle), P(SeriesConfig), P(Input), ctypes.c_long,
                                     SIM_SINK, ctypes.c_void_p, P(SimSummary)]),
        "zmp_model_steady": (_I, [P(Model), _D * NU, _D * NX_MAX]),
        "zmp_search_size": (ctypes.c_size_t, []),
        "zmp_search_config_default": (None, [P(SearchConfig)]),
        "zmp_search_init": (_I, [ctypes.c_void_p, P(Vehicle), P(Scenario), P(SearchConfig)]),
        "zmp_search_cell": (_I, [ctypes.c_void_p, _D, _D, P(SearchResult)]),
        "zmp_search_cell_profile": (_I, [ctypes.c_void_p, P(Profile), P(SearchResult)]),
        "zmp_stepper_init": (_I, [ctypes.c_void_p, P(Vehicle), _I, _D, _D, _D]),
        "zmp_stepper_set_speed": (_I, [ctypes.c_void_p, _D]),
        "zmp_stepper_yzmp": (None, [ctypes.c_void_p, P(_D), _D * NU, P(_D), P(_D)]),
        "zmp_stepper_step": (None, [ctypes.c_void_p, P(_D), _D * NU, P(_D)]),
        "zmp_stepper_add_yaw_moment": (_I, [ctypes.c_void_p]),
        "zmp_stepper_yzmp_mz": (None, [ctypes.c_void_p, P(_D), _D * NU, _D, P(_D), P(_D)]),
        "zmp_stepper_step_mz": (None, [ctypes.c_void_p, P(_D), _D * NU, _D, P(_D)]),
    }
    for name, (res, args) in protos.items():
        f = getattr(L, name)
        f.restype = res
        f.argtypes = args
    _lib = L
    return L


def strerror(status: int) -> str:
    return str(lib().zmp_strerror(status).decode())


def _check(status: int, what: str) -> None:
    if status != 0:
        raise ZmpError(status, f"{what}: {strerror(status)}")


def load_vehicle(path: str | os.PathLike[str] | None = None) -> Vehicle:
    """Load and validate a vehicle INI file; ZmpError carries the library's
    "file:line: key: what is wrong" message."""
    if path is None:
        path = default_vehicle_path()
    v, err = Vehicle(), Error()
    rc = lib().zmp_vehicle_load(os.fsencode(path), ctypes.byref(v), ctypes.byref(err))
    if rc != 0:
        msg = err.message.decode(errors="replace") or f"{path}: {strerror(rc)}"
        raise ZmpError(rc, msg)
    return v


def build_model(v: Vehicle, speed: float, kind: int = MODEL_ROLL) -> Model:
    m = Model()
    _check(lib().zmp_model_build(ctypes.byref(v), kind, speed, ctypes.byref(m)),
           "zmp_model_build")
    return m


def yaw_moment_model(v: Vehicle, m: Model) -> Model:
    """m with its second input the yaw moment of differential braking, N m
    (docs/braking.md), in place of the bank: superposed on m's part."""
    out = Model()
    _check(lib().zmp_model_yaw_moment(ctypes.byref(v), ctypes.byref(m), ctypes.byref(out)),
           "zmp_model_yaw_moment")
    return out


def discretize(m: Model, dt: float) -> tuple[list[list[float]], list[list[float]]]:
    """Exact ZOH discrete model at dt: (Ad, Bd) as nested lists, nx sized."""
    Ad, Bd = _MAT(), _BMAT()
    _check(lib().zmp_discretize(ctypes.byref(m), dt, Ad, Bd), "zmp_discretize")
    n = m.nx
    return ([[Ad[i][j] for j in range(n)] for i in range(n)],
            [[Bd[i][k] for k in range(NU)] for i in range(n)])


def trim(m: Model, bank: float) -> tuple[list[float], float]:
    """Straight-line trim on a bank: full state and steering."""
    x = (_D * NX_MAX)()
    d = _D()
    _check(lib().zmp_model_trim(ctypes.byref(m), bank, x, ctypes.byref(d)),
           "zmp_model_trim")
    return list(x[:m.nx]), d.value


def preview_rows(m: Model, horizon: float, method: int = BP_EXACT) -> Rows:
    r = Rows()
    _check(lib().zmp_preview_rows(ctypes.byref(m), horizon, method, ctypes.byref(r)),
           "zmp_preview_rows")
    return r


def rows_eval(r: Rows, x: Sequence[float], u: Sequence[float]) -> float:
    """yZMP in metres from preview rows, full state x and input [delta, bank]."""
    xs = (_D * NX_MAX)(*x)
    return float(lib().zmp_rows_eval(ctypes.byref(r), xs, (_D * NU)(*u)))


def state_derivative(m: Model, x: Sequence[float], u: Sequence[float]) -> list[float]:
    """xdot = A x + B u of the model: the plant's accelerations, for the IMU."""
    n = m.nx
    return [sum(m.A[i][j] * x[j] for j in range(n)) +
            m.B[i][0] * u[0] + m.B[i][1] * u[1] for i in range(n)]


class Sensors:
    """What the vehicle's sensors read (zmp_sensor_rows): z = C x + D u with
    z = [r, phidot, f_y, phi], f_y the specific force of an accelerometer
    accel_x ahead of the CG and accel_z above the roll axis (gravity in it:
    a_Gy + accel_x rdot + accel_z phiddot - g (phi + phi_t))."""

    def __init__(self, m: Model, accel_x: float = 0.0, accel_z: float = 0.0):
        C = ((_D * NX_MAX) * NM)()
        D = ((_D * NU) * NM)()
        _check(lib().zmp_sensor_rows(ctypes.byref(m), accel_x, accel_z, C, D),
               "zmp_sensor_rows")
        self.C = [list(r[:m.nx]) for r in C]
        self.D = [list(r) for r in D]

    def read(self, x: Sequence[float], u: Sequence[float]) -> list[float]:
        return [sum(c * xi for c, xi in zip(self.C[i], x)) +
                self.D[i][0] * u[0] + self.D[i][1] * u[1] for i in range(NM)]

    def imu(self, x: Sequence[float], u: Sequence[float]) -> tuple[float, float, float]:
        """(YawRate, RollRate, LatAccel) as the IMU frame carries them."""
        z = self.read(x, u)
        return z[Z_YAW_RATE], z[Z_ROLL_RATE], z[Z_LAT_ACCEL]


def lat_accel(m: Model, x: Sequence[float], u: Sequence[float]) -> float:
    """What the IMU's LatAccel reads: the specific force a_Gy - g (phi +
    phi_t) (a_Gy = Vdot + U r, the paper's Eq. 13) of an accelerometer on the
    roll axis under the CG."""
    return Sensors(m).read(x, u)[Z_LAT_ACCEL]


PROFILE_KINDS = {"none": PROFILE_NONE, "1": PROFILE_EVASIVE, "2": PROFILE_EVASIVE,
                 "evasive": PROFILE_EVASIVE, "fishhook": PROFILE_FISHHOOK,
                 "sine-dwell": PROFILE_SINE_DWELL}


def make_profile(kind: int, amplitude: float | None = None,
                 frequency: float | None = None, offset: float = 0.0,
                 start: float = 0.0) -> Profile:
    """A driver profile with the library's defaults for its kind; amplitude
    in rad, frequency in Hz override them."""
    p = Profile()
    lib().zmp_profile_default(ctypes.byref(p), kind)
    if amplitude is not None:
        p.amplitude = amplitude
    if frequency is not None:
        p.frequency = frequency
    p.offset = offset
    p.start = start
    return p


def profile_eval(p: Profile, t: float) -> float:
    return float(lib().zmp_profile_eval(ctypes.byref(p), t))


def profile_end(p: Profile) -> float:
    return float(lib().zmp_profile_end(ctypes.byref(p)))


def strategy_names() -> list[str]:
    """The library's one table of strategy names (zmp_strategy_name), by code."""
    names: list[str] = []
    while (n := lib().zmp_strategy_name(len(names)).decode()) != "?":
        names.append(n)
    return names


def strategy_parse(name: str) -> int:
    """The strategy of a name every command line and config file takes
    (zmp_strategy_parse); ZmpError for a name the library does not know."""
    out = _I()
    _check(lib().zmp_strategy_parse(name.encode(), ctypes.byref(out)), f"strategy '{name}'")
    return out.value


class GuardLogic:
    """The shared intervention logic (zmp_guard_*), for tools that need the
    library's decision outside zmp_simulate."""

    def __init__(self, cfg: GuardConfig):
        self.g = Guard()
        _check(lib().zmp_guard_init(ctypes.byref(self.g), ctypes.byref(cfg)),
               "zmp_guard_init")

    @staticmethod
    def default_config() -> GuardConfig:
        c = GuardConfig()
        lib().zmp_guard_config_default(ctypes.byref(c))
        return c

    def command(self, t: float, driver: float) -> float:
        return float(lib().zmp_guard_command(ctypes.byref(self.g), t, driver))

    def brake(self, v: Vehicle, t: float) -> BrakeRequest:
        """zmp_guard_brake: the brake request in effect at t (zero unless
        the strategy is brake or brake+steer)."""
        r = BrakeRequest()
        _check(lib().zmp_guard_brake(ctypes.byref(self.g), ctypes.byref(v), t, ctypes.byref(r)),
               "zmp_guard_brake")
        return r

    def step(self, t: float, yzmp_preview: float, steer_now: float) -> GuardOut:
        out = GuardOut()
        _check(lib().zmp_guard_step(ctypes.byref(self.g), t, yzmp_preview,
                                    steer_now, ctypes.byref(out)), "zmp_guard_step")
        return out

    def reset(self) -> None:
        lib().zmp_guard_reset(ctypes.byref(self.g))

    def attach_mpc(self, v: Vehicle, speed: float, cfg: MpcConfig | None = None,
                   kind: int = MODEL_ROLL) -> None:
        """STRATEGY_MPC: claim a generated solver (opaque memory of
        zmp_struct_size("zmp_mpc") bytes, released with release())."""
        L = lib()
        if cfg is None:
            cfg = mpc_config()
        self.mpc: ctypes.Array[ctypes.c_char] | None = \
            ctypes.create_string_buffer(L.zmp_struct_size(b"zmp_mpc"))
        _check(L.zmp_mpc_init(self.mpc, ctypes.byref(cfg)), "zmp_mpc_init")
        _check(L.zmp_mpc_set_vehicle(self.mpc, ctypes.byref(v), kind, speed),
               "zmp_mpc_set_vehicle")
        _check(L.zmp_guard_attach_mpc(ctypes.byref(self.g), self.mpc), "zmp_guard_attach_mpc")

    def set_mpc_speed(self, v: Vehicle, speed: float, kind: int = MODEL_ROLL) -> None:
        """The attached MPC's model at another speed (zmp_mpc_set_vehicle)."""
        _check(lib().zmp_mpc_set_vehicle(self.mpc, ctypes.byref(v), kind, speed),
               "zmp_mpc_set_vehicle")

    def release(self) -> None:
        if getattr(self, "mpc", None) is not None:
            lib().zmp_mpc_release(self.mpc)
            self.mpc = None

    def step_input(self, t: float, yzmp_preview: float, steer_now: float, driver: float,
                   xr: Sequence[float], bank: float, brake_now: float = 0.0) -> GuardOut:
        """zmp_guard_step_input: every strategy, the MPC with the state;
        brake_now the signed brake force in effect (N, brake+steer)."""
        out = GuardOut()
        xa = (_D * NR_MAX)(*xr)
        gin = GuardInput(yzmp_preview, steer_now, driver, xa, bank, brake_now)
        _check(lib().zmp_guard_step_input(ctypes.byref(self.g), t, ctypes.byref(gin),
                                          ctypes.byref(out)), "zmp_guard_step_input")
        return out


def brake_force_cap(v: Vehicle) -> float:
    """zmp_brake_force_cap: ZMP_BRAKE_MU x the static load of one front
    wheel, N (the default brake force limit)."""
    out = _D()
    _check(lib().zmp_brake_force_cap(ctypes.byref(v), ctypes.byref(out)), "zmp_brake_force_cap")
    return float(out.value)


def mpc_config(**kw: float) -> MpcConfig:
    """zmp_mpc_config_default with fields overridden by keyword."""
    c = MpcConfig()
    lib().zmp_mpc_config_default(ctypes.byref(c))
    for k, v in kw.items():
        setattr(c, k, v)
    return c


def sim_config(speed: float = 26.8, bank: float = math.radians(8.0),
               dt: float = 1e-3, profile: Profile | None = None,
               strategy: int = STRATEGY_NONE, preview: float = 0.33,
               duration: float = 0.0, threshold: float = 1.0,
               correction_duration: float = 0.0,
               kind: int = MODEL_ROLL, initial: int = INITIAL_ZERO,
               mpc: MpcConfig | None = None) -> SimConfig:
    """zmp_sim_config_default with these fields set; mpc: the MPC's settings
    for STRATEGY_MPC (the config keeps a pointer to them)."""
    c = SimConfig()
    lib().zmp_sim_config_default(ctypes.byref(c))
    c.scn.kind, c.scn.speed, c.scn.bank, c.scn.dt = kind, speed, bank, dt
    c.scn.duration, c.scn.initial = duration, initial
    if profile is not None:
        c.driver = profile
    c.strategy, c.preview, c.threshold = strategy, preview, threshold
    c.correction_duration = correction_duration
    if mpc is not None:
        c.mpc = ctypes.pointer(mpc)
    return c


def simulate(v: Vehicle, cfg: SimConfig) -> tuple[list[dict[str, Any]], SimSummary]:
    """Run zmp_simulate; returns (samples, summary) where each sample is a
    dict t, steer, yzmp_now, yzmp_preview, state, active, x (list)."""
    out, cb = _sample_sink(cfg.scn.kind)
    summ = SimSummary()
    _check(lib().zmp_simulate(ctypes.byref(v), ctypes.byref(cfg), cb, None,
                              ctypes.byref(summ)), "zmp_simulate")
    return out, summ


def simulate_summary(v: Vehicle, cfg: SimConfig) -> SimSummary:
    """zmp_simulate without a sink: its summary alone (a search's runs)."""
    summ = SimSummary()
    _check(lib().zmp_simulate(ctypes.byref(v), ctypes.byref(cfg), SIM_SINK(), None,
                              ctypes.byref(summ)), "zmp_simulate")
    return summ


def _sample_sink(kind: int) -> tuple[list[dict[str, Any]], Any]:
    """A list and the sink that appends each sample to it as a dict."""
    nx = NX_LAG if kind == MODEL_ROLL_LAG else NX
    out: list[dict[str, Any]] = []

    def sink(_ctx: Any, sp: Any) -> int:
        s = sp.contents
        out.append({"t": s.t, "steer": s.steer, "yzmp_now": s.yzmp_now,
                    "yzmp_preview": s.yzmp_preview, "state": s.state,
                    "active": s.active, "x": s.x[:nx], "speed": s.speed,
                    "brake_force": s.brake_force, "brake_side": s.brake_side})
        return 0

    return out, SIM_SINK(sink)


def series_config(dt: float = 0.01, preview: float = 0.33, strategy: int = STRATEGY_RETURN,
                  duration: float = 0.5 / 0.55, counter_amplitude: float = 0.0,
                  latch: int = 1, kind: int = MODEL_ROLL,
                  initial: int = INITIAL_ZERO) -> SeriesConfig:
    """zmp_simulate_series' settings: the paper's guard by default (latched,
    1/(2 x 0.55 Hz) half-cosines; correction #2 mirrors the steering)."""
    c = SeriesConfig()
    lib().zmp_series_config_default(ctypes.byref(c))
    c.kind, c.dt, c.initial, c.preview = kind, dt, initial, preview
    c.guard.strategy, c.guard.duration = strategy, duration
    c.guard.counter_amplitude, c.guard.latch = counter_amplitude, latch
    return c


def simulate_series(v: Vehicle, cfg: SeriesConfig, inputs: Sequence[Sequence[float]]
                    ) -> tuple[list[dict[str, Any]], SimSummary]:
    """zmp_simulate_series over [(steer, speed, bank), ...]: (samples, summary)
    like simulate()."""
    arr = (Input * len(inputs))(*[Input(*row) for row in inputs])
    out, cb = _sample_sink(cfg.kind)
    summ = SimSummary()
    _check(lib().zmp_simulate_series(ctypes.byref(v), ctypes.byref(cfg), arr, len(inputs),
                                     cb, None, ctypes.byref(summ)), "zmp_simulate_series")
    return out, summ


def steady_state(m: Model, steer: float, bank: float) -> list[float]:
    """Interior steady state at constant steering and bank (y = psi = 0)."""
    x = (_D * NX_MAX)()
    _check(lib().zmp_model_steady(ctypes.byref(m), (_D * NU)(steer, bank), x),
           "zmp_model_steady")
    return list(x[:m.nx])


class Search:
    """libzmp's minimum-preview search (zmp_search_*): the opaque context in
    memory of zmp_search_size() bytes, one scenario, a cell per call."""

    def __init__(self, v: Vehicle, speed: float = 26.8, bank: float = math.radians(8.0),
                 dt: float = 1e-3, kind: int = MODEL_ROLL, accept: float = 0.98,
                 preview_step: float = 0.01, preview_max: float = 1.5, strategy: int = 1):
        L = lib()
        # doubles: the context's alignment is a double's, as malloc's is
        self._mem = (_D * ((L.zmp_search_size() + 7) // 8))()
        scn = Scenario()
        L.zmp_scenario_default(ctypes.byref(scn))
        scn.kind, scn.speed, scn.bank, scn.dt = kind, speed, bank, dt
        scn.duration, scn.initial = 0.0, INITIAL_ZERO
        cfg = SearchConfig()
        L.zmp_search_config_default(ctypes.byref(cfg))
        cfg.strategy, cfg.accept = strategy, accept   # 1: ZMP_STRATEGY_RETURN (#1)
        cfg.preview_step, cfg.preview_max = preview_step, preview_max
        cfg.method = 0                                 # the paper's upward scan
        _check(L.zmp_search_init(self._mem, ctypes.byref(v), ctypes.byref(scn),
                                 ctypes.byref(cfg)), "zmp_search_init")
        self.L = L

    def cell(self, amplitude: float, frequency: float) -> dict[str, Any]:
        r = SearchResult()
        _check(self.L.zmp_search_cell(self._mem, amplitude, frequency, ctypes.byref(r)),
               "zmp_search_cell")
        return {"status": SEARCH_STATUS[r.status], "min_preview": r.min_preview,
                "peak_uncorrected": r.peak_uncorrected}


class Stepper:
    """zmp_stepper: the model at a varying speed (exact ZOH nodes every
    ZMP_SPEED_STEP, blended between), held in library-sized opaque memory
    so no layout is mirrored here."""

    def __init__(self, v: Vehicle, dt: float, preview: float, speed: float,
                 kind: int = MODEL_ROLL):
        n = lib().zmp_struct_size(b"zmp_stepper")
        self._mem = (_D * (n // 8 + 1))()
        _check(lib().zmp_stepper_init(self._mem, ctypes.byref(v), kind, dt, preview, speed),
               "zmp_stepper_init")
        self.speed = speed
        self.nx = NX_LAG if kind == MODEL_ROLL_LAG else NX
        self._x = (_D * NX_MAX)()
        self._xn = (_D * NX_MAX)()

    def set_speed(self, speed: float) -> None:
        if speed != self.speed:
            _check(lib().zmp_stepper_set_speed(self._mem, speed), "zmp_stepper_set_speed")
            self.speed = speed

    def _load(self, x: Sequence[float]) -> ctypes.Array[ctypes.c_double]:
        for i in range(self.nx):
            self._x[i] = x[i]
        return self._x

    def yzmp(self, x: Sequence[float], u: Sequence[float]) -> tuple[float, float]:
        """Normalised current and previewed yZMP."""
        a, b = _D(), _D()
        lib().zmp_stepper_yzmp(self._mem, self._load(x), (_D * NU)(*u), ctypes.byref(a),
                               ctypes.byref(b))
        return a.value, b.value

    def step(self, x: Sequence[float], u: Sequence[float]) -> list[float]:
        lib().zmp_stepper_step(self._mem, self._load(x), (_D * NU)(*u), self._xn)
        return list(self._xn[:self.nx])

    def add_yaw_moment(self) -> None:
        """Braking: the yaw moment as a third input (zmp_stepper_add_yaw_moment)."""
        _check(lib().zmp_stepper_add_yaw_moment(self._mem), "zmp_stepper_add_yaw_moment")

    def yzmp_mz(self, x: Sequence[float], u: Sequence[float], mz: float) -> tuple[float, float]:
        """yzmp() with the yaw moment mz (N m) held as well."""
        a, b = _D(), _D()
        lib().zmp_stepper_yzmp_mz(self._mem, self._load(x), (_D * NU)(*u), mz, ctypes.byref(a),
                                  ctypes.byref(b))
        return a.value, b.value

    def step_mz(self, x: Sequence[float], u: Sequence[float], mz: float) -> list[float]:
        lib().zmp_stepper_step_mz(self._mem, self._load(x), (_D * NU)(*u), mz, self._xn)
        return list(self._xn[:self.nx])



class Plant:
    """The vehicle stepped one period at a time: the library's model,
    discretised exactly (ZOH) at dt, at the speed of the moment
    (set_inputs; zmp_stepper), with the library's current-yZMP rows.
    The steering, speed and bank applied during a step are held over it."""

    def __init__(self, v: Vehicle, speed: float, dt: float, bank: float = 0.0,
                 kind: int = MODEL_ROLL, initial: int = INITIAL_ZERO):
        self.model = build_model(v, speed, kind)
        self.stepper = Stepper(v, dt, 0.0, speed, kind)
        self.dt, self.bank, self.speed = dt, bank, speed
        self.nx = self.model.nx
        if initial == INITIAL_TRIM:
            self.x, self.trim_steer = trim(self.model, bank)
        else:
            self.x, self.trim_steer = [0.0] * self.nx, 0.0
        self.vehicle, self.kind = v, kind
        self.sensors = Sensors(self.model)

    def set_inputs(self, speed: float, bank: float, mz: float = 0.0) -> None:
        """The speed, bank and braking yaw moment (N m) of the coming sample
        (zmp_simulate_series' order: set, read yZMP and IMU, then step)."""
        if speed != self.speed:
            self.stepper.set_speed(speed)
            # the IMU's rows at the new speed (Vdot, U r): exact, one model
            self.sensors = Sensors(build_model(self.vehicle, speed, self.kind))
        self.speed, self.bank, self.mz = speed, bank, mz

    mz = 0.0
    # (speed, ZOH column, yZMP per N m, IMU per N m) of the yaw moment
    _moment: tuple[float, list[float], float, tuple[float, float, float]] | None = None

    def _moment_part(self) -> tuple[float, list[float], float, tuple[float, float, float]]:
        """The yaw moment's model at this speed (zmp_model_yaw_moment,
        superposed on the bank model's by linearity): its ZOH column, and
        what it adds at once to yZMP and the IMU (through xdot)."""
        if self._moment is None or self._moment[0] != self.speed:
            ym = yaw_moment_model(self.vehicle, build_model(self.vehicle, self.speed, self.kind))
            _, bd = discretize(ym, self.dt)
            y = _D()
            _check(lib().zmp_yzmp_now(ctypes.byref(ym), (_D * NX_MAX)(), (_D * NU)(0.0, 1.0),
                                      ctypes.byref(y)), "zmp_yzmp_now")
            # the accelerometer feels the moment at once through Vdot (a_Gy
            # = Vdot + U r, the plant's sensor on the roll axis under the
            # CG); Sensors(ym) would read its second input as a bank
            imu = (0.0, 0.0, ym.B[X_V][1])
            self._moment = (self.speed, [r[1] for r in bd], y.value / (0.5 * self.vehicle.t_r),
                            imu)
        return self._moment

    def yzmp_now(self, steer: float) -> float:
        """Normalised current yZMP with this steering applied."""
        y = self.stepper.yzmp(self.x, (steer, self.bank))[0]
        return y + self._moment_part()[2] * self.mz if self.mz else y

    def imu(self, steer: float) -> tuple[float, float, float]:
        """(YawRate, RollRate, LatAccel) the IMU reads now."""
        z = self.sensors.imu(self.x, (steer, self.bank))
        if not self.mz:
            return z
        m = self._moment_part()[3]
        return z[0] + m[0] * self.mz, z[1] + m[1] * self.mz, z[2] + m[2] * self.mz

    def step(self, steer: float) -> None:
        x = self.stepper.step(self.x, (steer, self.bank))
        if self.mz:
            x = [a + b * self.mz for a, b in zip(x, self._moment_part()[1])]
        self.x = x
