zmp(1)

# NAME

zmp - rollover analysis with the previewed lateral zero-moment point

# SYNOPSIS

*zmp* _command_ [_options_]

*zmp* *--help* | *--version*

# DESCRIPTION

*zmp* is the analysis front end of libzmp, an implementation of Stankiewicz,
Brown and Brennan, "Preview Horizon Analysis for Vehicle Rollover Prevention
Using the Zero-Moment Point" (ASME JDSMC 137, 2015). It loads a vehicle file
(*zmp-vehicle*(5)), builds the linear 3-DOF roll model (lateral, yaw and roll,
with the terrain bank as an input) at a speed, and previews the normalised
lateral zero-moment point (yZMP) T seconds ahead with the exact matrix
exponential. |yZMP| >= 1 means a wheel lifts.

Every command prints *--help* with examples. Results go to standard output as
CSV (or text); messages and summaries go to standard error.

# COMMANDS

*info* *--vehicle* _FILE_ [*--speed* _U_] [*--bank* _DEG_] [*--tire-lag* | *--rigid*]
	Static figures: static stability factor, understeer gradient and the
	characteristic or critical speed, the modes of the model at _U_, and the
	steady-state yZMP margins on a flat road and on the bank.

*table* *--vehicle* _FILE_ [*--speeds* _A:B:STEP_] [*--horizons* _A:B:STEP_] [*--emit* csv|c] [*-o* _PATH_] [*--prefix* _NAME_] [*--tire-lag*]
	Preview rows K_x, K_u on a speed x horizon grid. *--emit c* writes
	_PATH_.c and _PATH_.h: const arrays and a look-up (cubic Hermite in speed)
	that needs no libm and no allocation, for an embedded target.

*bode* *--vehicle* _FILE_ *--speed* _U_ *--preview* _T_ [*--from* _HZ_] [*--to* _HZ_] [*--points* _N_] [*--format* csv|text]
	Frequency response from road-wheel angle to current and previewed yZMP
	(the paper's Fig. 9).

*sim* *--vehicle* _FILE_ *--maneuver* none|1|2|fishhook|sine-dwell [*--amplitude* _DEG_] [*--frequency* _HZ_] [*--preview* _S_] [*--no-correction*] ...
	One manoeuvre on the linear model (exact zero-order hold) with the
	intervention guard in the loop. CSV columns: t_s, steer_rad, yzmp_now,
	yzmp_preview, state. Manoeuvre 1 and 2 are the paper's evasive input
	(Eq. 26) with correction #1 (Eq. 27) or #2 (Eq. 28); fishhook and
	sine-dwell the NHTSA and FMVSS 126 inputs with correction #1.
	*--strategy mpc* [*--y-max* _Y_] [*--mpc-rho* _R_] [*--mpc-driver* live|held] [*--mpc-max-angle* _DEG_] [*--mpc-max-rate* _DEG/S_]
	corrects with the least intrusive steering instead (a QP over the
	horizon, its horizon the preview in 0.02 s steps); *held* targets the
	driver's steering before the take-over, as *zmpd*(8) does. The
	steering actuator's road-wheel angle and rate default to 35 degrees
	and 42.35 degrees/s (NHTSA's 720 degrees/s at the handwheel over 17:1).
	*--strategy brake* [*--brake-force* _N_] [*--brake-tau* _S_] [*--brake-duration* _S_]
	brakes the outer front wheel instead, as roll
	stability control does (its yaw moment and deceleration as inputs of
	the model, the speed falling; see _docs/braking.md_); the CSV gains
	speed_mps, brake_force_n and brake_side (+1 the front wheel at +y of
	the model, the left one on zmp's bus), the summary the time braking,
	the peak force and the speed lost. Force 0 (the default) is the
	vehicle's cap, 0.9 x its static front wheel load; tau 0.12 s; duration
	3 s.
	*--strategy brake+steer* [*--rho-brake* _W_] with the MPC's and the brake's
	options runs the MPC with the signed brake force of one front wheel as
	a second decision variable (weight _W_ per kN squared against the
	steering's deviation per degree squared): the steering, the yaw moment
	and the falling speed together; its force limit is *--brake-force*,
	its rate that limit over *--brake-tau*, its braking per intervention
	at most *--brake-duration*. CSV and summary as *brake*'s, and the
	MPC's counts.

*sim* *--vehicle* _FILE_ *--input* _SERIES.csv_ [*--strategy* none|return|counter|counter-only|mpc|brake|brake+steer] [*--latch* 0|1] [*--format* csv|summary|min-preview|peaks] [*--max-preview* _S_] ...
	A sampled input series (header t_s,steer_rad,speed_mps,bank_rad, as
	*zmp-script* writes from a manoeuvre script), the model at each
	sample's speed. *--format min-preview* prints the smallest preview on
	the 0.01 s lattice that keeps |yZMP| below 0.98 for this series (the
	paper's question asked of a script with varying speed); *--format
	peaks* the peak |yZMP| at every preview.

*sweep* *--vehicle* _FILE_ *--maneuver* 1|2|fishhook|sine-dwell *--amplitude* _LIST_ [*--frequency* _LIST_] [*--speed* _LIST_] [*--jobs* _N_] [*--format* csv|json] [*--method* linear|bisect] [*--max-preview* _S_] [*--strategy* mpc|brake|brake+steer]
	The minimum preview per cell of an amplitude x frequency (x speed) grid
	(the paper's section 4), on every core. _LIST_ is _A:B:STEP_ or _a,b,c_.
	The fishhook and the sine with dwell run over amplitude x speed. With
	*--strategy mpc* each cell's value is the fewest MPC horizon steps that
	keep the peak below 0.98. With *--strategy brake* it is the smallest
	preview for braking (full simulations at the falling speed), and a last
	column speed_lost_mps gives U0 - U(t_end) at that preview. With
	*--strategy brake+steer* it is the fewest horizon steps, as for *mpc*,
	and the columns speed_lost_mps, brake_peak_n and t_brake_s describe
	the run at that horizon. *--mpc-driver held* asks it of *zmpd*(8)'s
	variant (the driver's steering held before each take-over).

*peaks* *--vehicle* _FILE_ *--maneuver* 1|2 *--amplitude* _DEG_ *--frequency* _HZ_ [*--max-preview* _S_] [*--strategy* mpc|brake|brake+steer]
	Peak |yZMP| of the corrected run at every preview (the paper's Fig. 5).
	With *--strategy* each row is a full simulation of that strategy (and
	its options, as for *sim*): *brake* at every preview, *mpc* and
	*brake+steer* at every horizon in 0.02 s steps (CSV horizon_s,peak_now).

# COMMON OPTIONS

*--vehicle* _FILE_
	Vehicle file, *zmp-vehicle*(5). The shipped ones are in
	_@ZMP_DATADIR@/vehicles/_.

*--speed* _U_
	Longitudinal speed in m/s (default 26.8, the paper's 60 mph).

*--bank* _DEG_
	Terrain bank in degrees (default 8).

*--tire-lag*, *--rigid*
	The roll model with first-order tire lag (8 states), or the 2-DOF rigid
	model instead of the roll model.

*--dt* _S_, *--duration* _S_, *--initial* zero|trim
	Sample period (default 0.001 s), simulated time, and the initial state:
	zero (the paper) or the straight-line trim on the bank.

# EXIT STATUS

0 on success, 1 when a computation fails, 2 for a usage error or a bad
vehicle file (the message names _file:line: key: what_).

# EXAMPLES

```
zmp info --vehicle @ZMP_DATADIR@/vehicles/gmc2500-1989.ini --speed 26.8
zmp sim --vehicle @ZMP_DATADIR@/vehicles/gmc2500-1989.ini --maneuver 1 \
        --amplitude -8.5 --frequency 0.55 --preview 0.33 > run.csv
zmp sweep --vehicle @ZMP_DATADIR@/vehicles/gmc2500-1989.ini --maneuver 1 \
        --amplitude -24:-2:1 --frequency 0.15:1.2:0.025 > grid.csv
```

# SEE ALSO

*zmpd*(8), *zmp-vehicle*(5), *pkg-config*(1) (package _zmp_ for libzmp)
