zmpd.ini(5)

# NAME

zmpd.ini - configuration of the zmp rollover monitor zmpd

# SYNOPSIS

_@ZMP_CONFDIR@/zmpd.ini_, _@ZMP_CONFDIR@/zmpd-IFACE.ini_, *zmpd -c* _FILE_

# DESCRIPTION

An INI file: sections in brackets, *key = value* lines, comments from *;* or
*#* (also after a value, separated by a space). Every key is optional; a key
not set keeps its built-in default (the values below). An unknown section or
key, a value out of range or a syntax error stops zmpd with
_file:line: key: what_ and exit status 2.

zmpd reads the files given with *-c*, in order, later ones overriding
earlier ones; without *-c*, _@ZMP_CONFDIR@/zmpd.ini_ and then, for *-i* _IFACE_,
_@ZMP_CONFDIR@/zmpd-IFACE.ini_, each if it exists. Options on the command line
override every file. See *zmpd*(8).

# [zmpd]

*interface* = _IFACE_
	CAN interface (vcan0).

*vehicle* = _FILE_
	Vehicle file, *zmp-vehicle*(5) (_@ZMP_DATADIR@/vehicles/gmc2500-1989.ini_).

*horizon* = _S_
	Preview horizon T in seconds, 0 to 2.55 (0.4).

*strategy* = return|counter|mpc|brake|brake+steer|none
	Correction #1 (back to rest), #2 (counter-steer), the least intrusive
	steering (MPC), braking of the outer front wheel (ZMP_BRAKE_REQUEST),
	both (when the library's guard has it) or none (return).

*log_level* = err|warning|notice|info|debug
	(info)

*imu_period* = _S_
	The IMU cycle time; the observer gains are built for it, and the
	DEGRADED status of a silent bus is sent at this period (0.01).

*stale_cycles* = _N_
	An input is stale after this many of its cycle times without a valid
	frame, 1 to 100 (3).

*ttl_steps* = _N_
	TimeToLift resolution: horizon / ttl_steps, 1 to 100 (20).

# [guard]

*threshold* = _Y_
	The |previewed yZMP| that starts a correction, 0.1 to 4 (1.0).

*warn* = _Y_
	The |previewed yZMP| that raises WARNING; not above *threshold* (0.8).

*duration* = _S_
	Length of each half-cosine correction (0.909).

*counter_amplitude* = _RAD_
	The |A| of correction #2; 0 mirrors the steering at the trigger (0).

*rest* = _RAD_
	The steering angle the corrections return to (0).

*latch* = 0|1
	1: hold *rest* after a correction; 0: hand back to the driver (0).

*clock* = frames|samples
	Time corrections by receive timestamps (frames, a vehicle) or by IMU
	samples x *imu_period* (samples, a lockstep test bench) (frames).

*brake_force_max* = _N_
	*strategy = brake* and *brake+steer*: the force on the braked wheel, 0 to
	60000; 0 is the vehicle's 0.9 x static front wheel load (0).
	*brake+steer* plans within it, built up at most at *brake_force_max* /
	*brake_tau* per second, both lowered to *[limits]*.

*brake_tau* = _S_
	The brake pressure's first-order build-up and release, 0.01 to 2 (0.12).

*brake_duration* = _S_
	The guard's longest continuous brake request, 0.01 to 60 (3); for
	*brake+steer* the longest braking within one intervention (the MPC's
	force then ramps down while it may still steer).

# [mpc]

The MPC of *strategy = mpc* and *brake+steer* (docs/mpc.md, docs/braking.md);
its horizon is *horizon* in 0.02 s steps, one decision per IMU sample, its
actuator limits *[limits]*'s.

*y_max* = _Y_
	The bound on the normalised |yZMP| over the horizon, 0.1 to 1 (0.9).

*rho* = _W_
	The weight of the steering rate against the deviation from the
	driver's steering, 0 to 10000 (1).

*rho_brake* = _W_
	*brake+steer*: the weight of (kN of brake force)^2 against (degrees of
	steering deviation)^2, 1e-6 to 1e5 (1).

*max_iter* = _N_
	ADMM iterations per decision before it falls back, 1 to 100000 (4000).
	The slowest decisions measured (daemon/README.md, make bench) cost 8 to
	13 us an iteration with *brake+steer*: a few hundred outlast a 10 ms IMU
	period.

# [limits]

The authority of every request, applied after the guard.

*max_angle* = _RAD_, *max_rate* = _RAD/S_, *max_duration* = _S_
	SteerRequest: its magnitude, its change per second, and how long a
	correction may run before it is handed back (0.5, 2, 10).

*max_brake_force* = _N_, *max_decel* = _M/S^2_
	BrakeForce at most the smaller of *max_brake_force* and *max_decel* x
	the vehicle's mass (20000, 10).

*max_brake_rate* = _N/S_, *max_brake_duration* = _S_
	BrakeForce's change per second (from 0 at the start), and how long
	braking may run before the brakes are released (200000, 10).

# [observer]

Process noise as continuous power spectral densities and measurement noise
as standard deviations per sample:

*q_steer* (1.5e-5 rad^2 s), *q_lateral* (1.0e6 N^2 s), *q_roll*
(1.0e3 (N m)^2 s), *r_yaw_rate* (0.005 rad/s), *r_roll_rate* (0.005 rad/s),
*r_lat_accel* (0.05 m/s^2), *r_roll* (0.005 rad).

# [tables]

*model* = roll|roll_lag
	The 3-DOF roll model, or with tire lag (roll).

*speed_min* = _U_, *speed_step* = _DU_, *speeds* = _N_
	The speed grid of tables and gains: 5 m/s in steps of 0.5, 81 points
	(5 to 45 m/s). Outside it zmpd is DEGRADED; the grid must end at or
	below 80 m/s.

# EXAMPLE

_@ZMP_CONFDIR@/zmpd-can0.ini_, for the bus of one truck:

```
[zmpd]
vehicle  = @ZMP_CONFDIR@/truck.ini
horizon  = 0.5
strategy = counter

[guard]
warn = 0.7
```

# FILES

_@DOCDIR@/examples/zmpd.ini.example_
	Every key with its default and a comment.

# SEE ALSO

*zmpd*(8), *zmp-vehicle*(5)
