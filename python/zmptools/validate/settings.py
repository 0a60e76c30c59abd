"""The settings both models share in zmp-validate, and zmpd's shipped ones."""

SPEED = 26.8             # m/s, the paper's 60 mph
BANK = 0.0               # the multibody model has no bank; see docs/validation.md
DT = 2e-3                # s, both models (RK4 step of the multibody model)
ACCEPT = 0.98            # linear: corrected peak below this counts as prevented
PREVIEW_STEP = 0.01
PREVIEW_MAX = 1.5
SETTLE_AFTER = 1.5       # s simulated after a correction ends before "no lift"
SCAN_TOP = 0.6           # s: the multibody search scans down from here ...
SCAN_COARSE = 0.05       # s: ... in these steps, then in PREVIEW_STEP
MPC_STEP = 0.02          # s: the MPC's prediction step (zmp_mpc_config_default)
MPC_Y_MAX = (0.9, 0.7, 0.5)   # bounds tried on the multibody model

# zmpd's shipped settings (daemon/zmpd.ini, zmpd_config_default): model roll,
# horizon 0.4 s, the guard's defaults (threshold 1, half-cosines of 0.909 s,
# hand-back), and for strategy = mpc the MPC's y_max 0.9.
ZMPD_HORIZON = 0.4
ZMPD_Y_MAX = 0.9
