zmpd(8)

# NAME

zmpd - rollover monitor on a SocketCAN bus (previewed lateral zero-moment point)

# SYNOPSIS

*zmpd* [*-i* _IFACE_] [*-m* _VEHICLE_] [*-c* _FILE_]... [*-H* _S_] [*-s* _NAME_] [*-l* _LEVEL_]

*zmpd* *--replay* _LOG_ [*-o* _FILE_] [*--stats*] [_options_]

# DESCRIPTION

*zmpd* reads IMU, STEERING and VEHICLE_SPEED frames (and optionally
IMU_ATTITUDE and ROAD) from a CAN interface, estimates the roll state with a
steady-state Kalman observer, previews the normalised lateral zero-moment
point (yZMP) _T_ seconds ahead from per-speed tables, and answers every IMU
frame with ZMP_STATUS. When the previewed |yZMP| reaches the threshold it
starts a bounded steering correction, sent as ZMP_CORRECTION after each IMU
frame until it ends (with *--strategy brake*, a bounded brake request on the
outer front wheel, ZMP_BRAKE_REQUEST, instead; with *brake+steer*, both). ZMP_DIAG carries supervision counters every second. The
bus contract is the DBC file _@ZMP_DATADIR@/zmp.dbc_.

A frame with a wrong length, CRC, counter or an out-of-range signal is
counted (ZMP_DIAG) and dropped, never acted on. An input that sends no valid
frame for *stale_cycles* of its cycle times is stale: zmpd goes DEGRADED and
sends no corrections until it re-qualifies.

On a silent bus (from start, or whenever the IMU is missing or stale) zmpd
has no sample to answer and sends ZMP_STATUS on its own timer: State DEGRADED,
ImuCounterEcho 0, every *imu_period* (10 ms by default, the IMU's cycle time),
so that a peer can tell a dead zmpd from a dead IMU.

# OPTIONS

*-i*, *--interface* _IFACE_
	CAN interface (default vcan0).

*-m*, *--vehicle* _FILE_
	Vehicle file, *zmp-vehicle*(5) (default
	_@ZMP_DATADIR@/vehicles/gmc2500-1989.ini_).

*-c*, *--config* _FILE_
	Configuration file, *zmpd.ini*(5). Repeatable: the files are read in the
	order given and later ones override earlier ones. With *-c*, no other
	file is read. Command-line options override every file.

*-b*, *--binding* _FILE_
	Which frames carry the inputs, *zmp-binding*(5) (default: the zmp.dbc
	layout, compiled in).

*-H*, *--horizon* _S_
	Preview horizon in seconds, 0 to 2.55 (default 0.4).

*-s*, *--strategy* _NAME_
	*return* (correction #1: steer back to rest), *counter* (correction #2:
	counter-steer), *mpc* (the least intrusive steering), *brake*
	(differential braking of the outer front wheel, sent as
	ZMP_BRAKE_REQUEST; no steering correction), *brake+steer* (the MPC with
	the brake force of one front wheel as a second decision variable: both
	ZMP_CORRECTION and ZMP_BRAKE_REQUEST, planned within *[limits]*) or
	*none* (warn only).

*-l*, *--log-level* _LEVEL_
	*err*, *warning*, *notice*, *info* (default) or *debug*. *-v* is
	*--log-level debug*.

*-r*, *--replay* _LOG_
	Offline: read a *candump -L* log (*-* for standard input) instead of a
	bus and write the output frames as a *candump -L* log.

*-o*, *--output* _FILE_
	Replay output (default standard output).

*--stats*
	After a replay, log the counters and the peak memory.

*-h*, *--help*, *--version*
	Help or version, then exit.

# CONFIGURATION FILES

Without *-c*, zmpd reads _@ZMP_CONFDIR@/zmpd.ini_ if it exists, then, when *-i*
_IFACE_ is given, _@ZMP_CONFDIR@/zmpd-IFACE.ini_ if it exists (settings for that
bus only); with neither file, the built-in defaults. A file that exists but
cannot be read or parsed is an error. The start line in the log names the
files read, or says "built-in defaults".

# SIGNALS

*SIGHUP*
	Reload the vehicle file and rebuild tables and gains without closing
	the socket; on failure the old vehicle stays.

*SIGUSR1*
	Log the counters.

*SIGINT*, *SIGTERM*
	Exit with status 128 + signal.

# EXIT STATUS

0 after a replay; 1 when the vehicle or the tables cannot be built or the
interface cannot be opened; 2 for a usage or configuration error. zmpd never
exits because of anything on the bus.

# SYSTEMD

*systemctl enable --now zmpd@can0* runs one monitor per interface
(*zmpd -i can0*, reading _@ZMP_CONFDIR@/zmpd.ini_ and _@ZMP_CONFDIR@/zmpd-can0.ini_);
*zmpd.service* runs one on the interface named in _@ZMP_CONFDIR@/zmpd.ini_. Both
run zmpd as a *DynamicUser* (a user allocated at start, no account to create)
without capabilities, in a sandbox; extra options go in _/etc/default/zmpd_
as *ZMPD_OPTS=*"...". *systemctl reload* sends SIGHUP. An example
systemd-networkd file that brings can0 up at 500 kbit/s is
_@DOCDIR@/examples/80-can0.network_.

# FILES

_@ZMP_CONFDIR@/zmpd.ini_, _@ZMP_CONFDIR@/zmpd-IFACE.ini_
	Configuration, *zmpd.ini*(5).

_@ZMP_DATADIR@/zmp.dbc_
	The bus contract (messages, signals, scaling, cycle times).

_@ZMP_DATADIR@/vehicles/_
	Vehicle files, *zmp-vehicle*(5).

# EXAMPLES

```
zmpd -i can0 --vehicle @ZMP_CONFDIR@/truck.ini --horizon 0.4
zmpd -c @ZMP_CONFDIR@/zmpd.ini -c site.ini -i can1
zmpd --replay maneuver.log -o zmpd-out.log --stats
candump -L vcan0 | zmpd --replay - | grep ' 180#'
cantools monitor -i socketcan -c can0 @ZMP_DATADIR@/zmp.dbc
```

# SEE ALSO

*zmpd.ini*(5), *zmp-vehicle*(5), *zmp-binding*(5), *zmp*(1), *candump*(1),
*systemd.network*(5), *systemd.exec*(5)
