/*
 * zmp_cli.h - what the subcommands of the `zmp` CLI share: option parsing
 * helpers and the vehicle/scenario options every analysis takes.
 */
#ifndef ZMP_CLI_H
#define ZMP_CLI_H

#include "zmp.h"

#include <stdio.h>

#define CLI_PI 3.14159265358979323846
#define CLI_DEG (CLI_PI / 180.0)
/* Longest value list one option takes (A:B:STEP or a,b,c). */
#define CLI_MAX_LIST 4096
/* Most cells one sweep computes (amplitudes x frequencies x speeds): the
 * paper's 989-cell grid takes about 0.4 s on two cores, this about 7 min. */
#define CLI_MAX_CELLS 1000000

typedef struct cli_list {
    int n;
    double v[CLI_MAX_LIST];
} cli_list;

/* Print "zmp <cmd>: message" on stderr; returns 2 (usage) for chaining. */
int cli_usage_error(const char *cmd, const char *fmt, ...);
int cli_error(const char *cmd, const char *fmt, ...);
/* Parse a finite number, naming the option on error. */
int cli_number(const char *cmd, const char *opt, const char *s, double *out);
int cli_int(const char *cmd, const char *opt, const char *s, int *out);
/* An integer in [lo, hi]; the message gives the range. */
int cli_int_in(const char *cmd, const char *opt, const char *s, int lo, int hi, int *out);
/* "A:B:STEP" (inclusive, tolerant of rounding) or "a,b,c" or one value. */
int cli_list_parse(const char *cmd, const char *opt, const char *s, cli_list *out);
/* An output file that appears whole or not at all: written as PATH.XXXXXX
 * in the same directory, renamed to PATH by cli_out_commit.  Both print
 * "zmp <cmd>: ..." and return 1 on failure. */
typedef struct cli_out {
    FILE *f;
    char path[1100];
    char tmp[1120];
} cli_out;
int cli_out_open(const char *cmd, const char *path, cli_out *o);
int cli_out_commit(const char *cmd, cli_out *o);
void cli_out_abort(cli_out *o);
/* A C identifier zmp_codegen_c accepts as a prefix. */
int cli_c_identifier(const char *s);
/* A file name without directory: letters, digits and . _ - + only. */
int cli_plain_file_name(const char *s);
/* Load a vehicle file, printing the file:line message on error. */
int cli_vehicle(const char *cmd, const char *path, zmp_vehicle *v);
int cli_model_kind(int tire_lag, int rigid);
const char *cli_guard_state_name(zmp_guard_state s);

/* ---- the sampled input series (zmp_input.c, docs/scenarios.md) ---------- */
#ifndef CLI_INPUT_MAX_ROWS
#define CLI_INPUT_MAX_ROWS                                                                         \
    1000000L /* 10^4 s at the 10 ms IMU period, 24 MB:                                             \
                far past any manoeuvre, short of a                                                 \
                runaway file (refused unread by size) */
#endif
#define CLI_INPUT_MAX_LINE 256    /* characters a row: 4 numbers in %.17g fit */
#define CLI_INPUT_TIME_TOL 1e-6   /* s: t_s written with 6 decimals is on grid */
#define CLI_INPUT_MIN_DT 1e-4     /* s */
#define CLI_INPUT_MAX_DT 0.1      /* s: coarser than 10 Hz misses the roll mode */
#define CLI_INPUT_MAX_STEER 1.0   /* rad of road-wheel angle (57 deg) */
#define CLI_INPUT_MAX_SPEED 100.0 /* m/s */
#define CLI_INPUT_MAX_BANK 0.5    /* rad (29 deg) */

/* Read a series (header t_s,steer_rad,speed_mps,bank_rad; t from 0 on one
 * grid).  0 with *out malloc'd (n samples, period dt), or 2 with
 * "file:line: column: what" in err. */
int cli_input_read(const char *path, zmp_input **out, long *n, double *dt, char *err,
                   size_t errlen);
/* The same from an open stream; origin names it in messages. */
int cli_input_read_file(FILE *f, const char *origin, zmp_input **out, long *n, double *dt,
                        char *err, size_t errlen);

int cmd_info(int argc, char **argv);
int cmd_table(int argc, char **argv);
int cmd_bode(int argc, char **argv);
int cmd_sim(int argc, char **argv);
int cmd_sweep(int argc, char **argv);
int cmd_peaks(int argc, char **argv);

#endif
