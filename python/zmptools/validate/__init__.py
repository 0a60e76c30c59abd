"""zmp-validate: libzmp's linear roll model against CommonRoad's multibody model.

The paper checked its linear model against CarSim (its Figs. 6, 8(b), 14(b));
this is the open equivalent.  The same steering goes through

  linear      libzmp's zmp_simulate / zmp_search_cell (ctypes, zmptools.lib);
  multibody   vehicle_dynamics_mb of commonroad-vehicle-models (zmptools.mb),
              with the library's guard (zmp_guard_step/command) in the loop and
              the library's preview rows evaluated on the multibody state mapped
              to [V r phidot phi].

Wheel lift: linear |normalised yZMP| >= 1; multibody any vertical tire force
below 2.5 % of its static load (the paper's CarSim criterion, 2-3 %).

    python -m zmptools.validate table                 lift times, peaks, min preview
    python -m zmptools.validate contour --out DIR     Fig. 8(a)/(b)-style contours
    python -m zmptools.validate trace --amplitude 3 --frequency 0.6 --out f.png
    python -m zmptools.validate mpc | brake | brake+steer   the strategies beyond the paper

One module per job: settings (the shared constants), maneuver (the steering
both models get), linear (the library's side), multibody (the multibody
vehicle under the library's guard), mb_search (its minimum preview), table,
contour, trace, defaults (zmpd's shipped settings), mpc (mpc and brake+steer),
brake, script_compare, and
command (the command line).  Only multibody and the modules above it need
the [validate] extra; command says what to install when it is missing.
"""
from .command import main

__all__ = ["main"]
