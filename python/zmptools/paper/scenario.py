"""The paper's scenario and the grids make paper sweeps: vehicles, amplitude
and frequency ranges, the cases its figures single out, and the standard
tests and the MPC grid beyond it."""

VEHICLES = {
    "v1": "vehicles/gmc2500-1989.ini",
    "v2": "vehicles/gmc2500-1989-v2.ini",
    "v3": "vehicles/gmc2500-1989-v3.ini",
}
AMPLITUDES = "-24:-2:1"        # deg, steering toward the slope
FREQUENCIES = "0.15:1.2:0.025"  # Hz
SKID_HZ = 0.8                  # tire-skid threshold of the paper's Ref. [26]
BAND = (0.97, 0.98)            # the paper's acceptance band for peak yZMP
EXAMPLE = (-8.5, 0.55)         # Figs. 5, 6, 11, 12
WORST = (-23.0, 0.16)          # the paper's largest preview, Fig. 17
SPEED_CASE = (-23.0, 0.2)      # Fig. 15
SPEEDS = "10:40:2"
BODE_PREVIEW = 0.33
# The standard rollover tests (beyond the paper): NHTSA fishhook and FMVSS 126
# sine with dwell run on flat pavement, so bank 0 and one steering sign
# (the model is symmetric there); road-wheel amplitudes x speeds.
STANDARD = {  # name: (maneuver, amplitudes deg, speeds m/s)
    "fishhook": ("fishhook", "1:15:0.5", "10:40:1"),
    "sine_dwell": ("sine-dwell", "1:15:0.5", "10:40:1"),
}
STANDARD_BANK = 0.0
STANDARD_CASE = 22.35          # m/s, 50 mph: NHTSA's fishhook entry speed
# MPC against correction #1 (beyond the paper): every other amplitude and
# frequency of the paper's grid, so that make paper stays a few minutes.
MPC_AMPLITUDES = "-24:-2:2"
MPC_FREQUENCIES = "0.15:1.2:0.05"
MPC_STEP = 0.02                # s, the MPC's prediction step (zmp_mpc_config_default)


GRIDS = {  # name: (vehicle, maneuver, extra options)
    "grid1": ("v1", 1, ()),
    "grid2": ("v1", 2, ()),
    "grid1_lag": ("v1", 1, ("--tire-lag",)),
    "grid2_lag": ("v1", 2, ("--tire-lag",)),
    "grid1_trim": ("v1", 1, ("--initial=trim",)),
    "grid1_v2": ("v2", 1, ()),
    "grid1_v3": ("v3", 1, ()),
    "grid1_bank0": ("v1", 1, ("--bank=0",)),
    "grid1_bank4": ("v1", 1, ("--bank=4",)),
}
