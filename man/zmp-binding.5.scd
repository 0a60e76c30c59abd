zmp-binding(5)

# NAME

zmp-binding - which frames of a vehicle's bus carry zmpd's inputs

# SYNOPSIS

*zmpd --binding* _FILE_, *binding =* _FILE_ in *zmpd.ini*(5), *zmp-replay --binding* _FILE_

# DESCRIPTION

A binding file tells *zmpd*(8) which CAN frames carry its inputs and how to
decode them, so that zmpd runs on a vehicle's own bus without a rebuild. The
zmp.dbc layout is itself a binding (_@ZMP_DATADIR@/bindings/zmp.bind.ini_),
compiled into zmpd as its default. *zmp-bind* writes one from the vehicle's
DBC file.

The file is INI: sections in brackets, *key = value*, comments from *;* or
*#* at the start of a line or after white space, at most 511 characters a
line and 64 KiB a file. Numbers are decimal or *0x* hex. Every mistake is
reported as _file:line: key: what_ and zmpd exits with status 2.

# INPUTS

*road_wheel_angle* or *steering_wheel_angle* (one of the two; the second
needs *steering_ratio*), *speed*, *yaw_rate* and *lat_accel* are required;
*roll_rate*, *roll_angle* and *bank* are optional (the observer uses the
bound sensors whose frames are fresh). The COVESA VSS names
(*Vehicle.Speed*, *Vehicle.AngularVelocity.Yaw*, ...) are accepted as
aliases. Signs are those of zmp.dbc (ISO 8855: left and counter-clockwise
positive); an input with the opposite sign gets *invert = 1*.

# [binding]

*name*
	A name for the logs (optional).

*dbc*
	The DBC the file was made from; zmpd ignores it, the Python tools
	encode with it.

*sample_on*
	The message whose arrival runs one observer step and one ZMP_STATUS
	(default: the one carrying *yaw_rate*).

*steering_ratio*
	1 to 100; required with *steering_wheel_angle*.

# [output]

*status*, *correction*, *diag*, *brake*
	The ids of ZMP_STATUS, ZMP_CORRECTION, ZMP_DIAG and ZMP_BRAKE_REQUEST.
	All but *brake* required (without it zmpd refuses the brake strategies);
	all distinct, none ZMP_DIAG2's (*diag* + 1), and not an input's id. An
	id above 0x7FF, or written with eight hex digits, is 29-bit.

# [message NAME]

One per bound frame, at most 12.

*id* or *pgn*
	The CAN id, or a J1939 parameter group number (29-bit; priority and,
	for PDU1, destination ignored), with *source_address* to accept one
	sender only.

*length*
	Frame length, 1 to 8 bytes; another length is counted and dropped.

*cycle_ms*
	The message's cycle time: stale after *stale_cycles* of it.

*counter_start_bit*, *counter_length*, *counter_byte_order*, *counter_modulus*
	An optional message counter that must step by one.

*checksum_start_bit*, *checksum_length*, *checksum_byte_order*, *checksum_signed*, *checksum_kind*
	An optional 8-bit checksum: *zmp_crc8* (CRC-8 SAE J1850 as in zmp.dbc)
	or *toyota*.

*mux_start_bit*, *mux_length*, *mux_byte_order*
	The multiplexer switch, for inputs with *mux_value*.

*used_bits*, *unused_bits*
	16 hex digits of the bits the DBC uses; *unused_bits = zero* drops a
	frame with another bit set (default *ignore*).

# [input NAME]

*message*, *signal*
	The *[message]* section that carries it, and the DBC signal's name.

*start_bit*, *length*, *byte_order*, *signed*
	DBC numbering (*intel* or *motorola*), 1 to 64 bits, two's complement
	when *signed = 1*.

*factor*, *offset*, *minimum*, *maximum*, *unit*
	The DBC's scaling and range; a raw value outside the range drops the
	frame.

*scale*, *invert*
	SI value = DBC value x *scale*, negated when *invert = 1*.

*mux_value*
	Decode only under this multiplexer value.

# FILES

_@ZMP_DATADIR@/bindings/_
	The shipped bindings: *zmp.bind.ini* (the default), *j1939-vdc.bind.ini*
	(a J1939 truck), *gm-global-a.bind.ini* (a GM passenger car).

# SEE ALSO

*zmpd*(8), *zmpd.ini*(5), *zmp-vehicle*(5)
