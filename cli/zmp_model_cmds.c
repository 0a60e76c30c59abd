/*
 * zmp_model_cmds.c - the subcommands about a vehicle's linear model:
 * info (static figures), table (preview rows) and bode (Fig. 9).
 */
#define _GNU_SOURCE
#include "zmp_cli.h"

#include <getopt.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

enum {
    OPT_VEHICLE = 256,
    OPT_SPEED,
    OPT_BANK,
    OPT_LAG,
    OPT_RIGID,
    OPT_SPEEDS,
    OPT_HORIZONS,
    OPT_EMIT,
    OPT_PREFIX,
    OPT_PREVIEW,
    OPT_FROM,
    OPT_TO,
    OPT_POINTS,
    OPT_FORMAT
};

/* ---- info ------------------------------------------------------------ */

static void info_help(FILE *f)
{
    fprintf(f, "usage: zmp info --vehicle FILE [--speed U] [--bank DEG] [--tire-lag | --rigid]\n"
               "\n"
               "Static figures of a vehicle: static stability factor (Eq. 31), understeer\n"
               "gradient and characteristic or critical speed, the modes of the linear model\n"
               "at speed U, and steady-state yZMP margins (steering and lateral acceleration\n"
               "at which a steady turn lifts a wheel) on a flat road and on the bank.\n"
               "\n"
               "  --vehicle FILE  vehicle INI file (vehicles/README.md)\n"
               "  --speed U       longitudinal speed, m/s (default 26.8)\n"
               "  --bank DEG      terrain bank for the margins, degrees (default 8)\n"
               "  --tire-lag      roll model with first-order tire lag\n"
               "  --rigid         2-DOF rigid model (no roll)\n"
               "\n"
               "example:\n"
               "  zmp info --vehicle vehicles/gmc2500-1989.ini --speed 26.8\n");
}

/* Normalised steady-state yZMP for steering d and bank b. */
static int steady_norm(const zmp_model *m, double d, double b, double *y, double *ay)
{
    const double u[ZMP_NU] = { d, b };
    double x[ZMP_NX_MAX];
    int rc = zmp_model_steady(m, u, x);
    if (rc == ZMP_OK)
        rc = zmp_yzmp_now(m, x, u, y);
    if (rc != ZMP_OK)
        return rc;
    *y /= m->half_track;
    *ay = m->speed * x[ZMP_X_R]; /* Vdot = 0 in a steady turn */
    return ZMP_OK;
}

static void margin_line(const zmp_model *m, double bank)
{
    double y0, y1, ay0, ay1;
    if (steady_norm(m, 0.0, bank, &y0, &ay0) || steady_norm(m, 1.0, bank, &y1, &ay1)) {
        printf("  (no steady state at this speed)\n");
        return;
    }
    const double gain = y1 - y0, again = ay1 - ay0;
    for (int side = -1; side <= 1; side += 2) {
        const double d = (side - y0) / gain;
        printf("    lift %s side: steady road-wheel angle %+7.2f deg, a_y %+6.2f m/s^2 (%+.2f g)\n",
               side > 0 ? "+y" : "-y", d / CLI_DEG, ay0 + again * d, (ay0 + again * d) / m->g);
    }
}

int cmd_info(int argc, char **argv)
{
    static const struct option opts[] = { { "vehicle", required_argument, 0, OPT_VEHICLE },
                                          { "speed", required_argument, 0, OPT_SPEED },
                                          { "bank", required_argument, 0, OPT_BANK },
                                          { "tire-lag", no_argument, 0, OPT_LAG },
                                          { "rigid", no_argument, 0, OPT_RIGID },
                                          { "help", no_argument, 0, 'h' },
                                          { 0, 0, 0, 0 } };
    const char *path = NULL;
    double U = 26.8, bank_deg = 8.0;
    int lag = 0, rigid = 0, o;
    optind = 1;
    while ((o = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (o) {
        case OPT_VEHICLE: path = optarg; break;
        case OPT_SPEED:
            if (cli_number("info", "--speed", optarg, &U))
                return 2;
            break;
        case OPT_BANK:
            if (cli_number("info", "--bank", optarg, &bank_deg))
                return 2;
            break;
        case OPT_LAG: lag = 1; break;
        case OPT_RIGID: rigid = 1; break;
        case 'h': info_help(stdout); return 0;
        default: return cli_usage_error("info", "bad option");
        }
    }
    zmp_vehicle v;
    if (cli_vehicle("info", path, &v))
        return 1;
    if (!(U > 0.0))
        return cli_usage_error("info", "--speed must be positive");
    double kus, vcrit;
    zmp_vehicle_understeer(&v, &kus, &vcrit);
    const double L = v.a + v.b;
    printf("vehicle      %s (%s)\n", v.name[0] ? v.name : "(unnamed)", path);
    printf("SSF          %.3f  (T_r / 2h = %.3f / (2 x %.3f))\n", zmp_vehicle_ssf(&v), v.t_r, v.h);
    printf("wheelbase    %.3f m, %.1f %% of the weight on the front axle\n", L, 100.0 * v.b / L);
    if (kus > 0.0)
        printf("understeer   K_us = %.5f rad/(m/s^2) = %.2f deg/g: understeering, "
               "characteristic speed %.1f m/s\n",
               kus, kus * v.g / CLI_DEG, sqrt(L / kus));
    else if (kus < 0.0)
        printf("understeer   K_us = %.5f rad/(m/s^2) = %.2f deg/g: OVERSTEERING, "
               "critical speed %.1f m/s%s\n",
               kus, kus * v.g / CLI_DEG, vcrit, U >= vcrit ? " (unstable at this speed)" : "");
    else
        printf("understeer   neutral steer\n");

    zmp_model m;
    int rc = zmp_model_build(&v, cli_model_kind(lag, rigid), U, &m);
    if (rc)
        return cli_error("info", "model at %g m/s: %s", U, zmp_strerror(rc));
    double re[ZMP_NX_MAX], im[ZMP_NX_MAX];
    int n;
    zmp_model_eigenvalues(&m, re, im, &n);
    printf("model        %s at U = %.2f m/s\n",
           rigid ? "2-DOF rigid"
           : lag ? "3-DOF roll with tire lag"
                 : "3-DOF roll",
           U);
    printf("modes        ");
    int stable = 1;
    for (int i = 0; i < n; i++) {
        if (im[i] < 0.0)
            continue; /* print each complex pair once */
        if (re[i] > 1e-9)
            stable = 0;
        if (im[i] > 0.0) {
            const double wn = hypot(re[i], im[i]);
            printf("%s%.4f +/- %.4fj (%.2f Hz, zeta %.2f)", i ? ", " : "", re[i], im[i],
                   wn / (2 * CLI_PI), -re[i] / wn);
        } else {
            printf("%s%.4f", i ? ", " : "", re[i]);
        }
    }
    printf("\n             %s\n",
           stable ? "stable (the two zeros are lateral position and heading)" : "UNSTABLE");
    double y;
    printf("yZMP margins (steady turns, normalised yZMP = +/-1)\n");
    printf("  flat road:\n");
    margin_line(&m, 0.0);
    const double bank = bank_deg * CLI_DEG;
    double x0[ZMP_NX_MAX], dtrim;
    if (zmp_model_trim(&m, bank, x0, &dtrim) == ZMP_OK) {
        const double u[ZMP_NU] = { dtrim, bank };
        zmp_yzmp_now(&m, x0, u, &y);
        printf("  bank %.1f deg: straight-line trim steers %+.3f deg, normalised yZMP %+.3f\n",
               bank_deg, dtrim / CLI_DEG, y / m.half_track);
    }
    margin_line(&m, bank);
    return 0;
}

/* ---- table ------------------------------------------------------------ */

static void table_help(FILE *f)
{
    fprintf(f,
            "usage: zmp table --vehicle FILE [--speeds A:B:STEP] [--horizons A:B:STEP]\n"
            "                 [--emit csv|c] [-o PATH] [--prefix NAME] [--tire-lag]\n"
            "\n"
            "Preview rows of yZMP on a grid of speeds and horizons:\n"
            "  yZMP(t+T) = sum kx_i x_i + ku_0 delta + ku_1 phi_t + h_sr phi_t   (metres)\n"
            "over the full state x = [y V r phidot phi psi (Fyf Fyr)].\n"
            "\n"
            "  --speeds A:B:STEP    m/s (default 5:45:0.5)\n"
            "  --horizons A:B:STEP  s (default 0:1.5:0.01)\n"
            "  --emit csv           one row per (speed, horizon), exact values (default)\n"
            "  --emit c             PATH.c and PATH.h: const arrays and a look-up function\n"
            "                       (cubic Hermite in speed) for a target without libm\n"
            "  -o PATH              output file (csv) or base name (c); csv default stdout\n"
            "  --prefix NAME        C symbol prefix (default zmp_tab)\n"
            "\n"
            "examples:\n"
            "  zmp table --vehicle vehicles/gmc2500-1989.ini --speeds 20:30:1 --horizons 0:1:0.1\n"
            "  zmp table --vehicle vehicles/gmc2500-1989.ini --emit c -o build/gmc_table\n");
}

static int grid_from_list(const cli_list *l, zmp_grid *g)
{
    g->start = l->v[0];
    g->n = l->n;
    g->step = l->n > 1 ? l->v[1] - l->v[0] : 1.0;
    return 0;
}

int cmd_table(int argc, char **argv)
{
    static const struct option opts[] = { { "vehicle", required_argument, 0, OPT_VEHICLE },
                                          { "speeds", required_argument, 0, OPT_SPEEDS },
                                          { "horizons", required_argument, 0, OPT_HORIZONS },
                                          { "emit", required_argument, 0, OPT_EMIT },
                                          { "prefix", required_argument, 0, OPT_PREFIX },
                                          { "tire-lag", no_argument, 0, OPT_LAG },
                                          { "help", no_argument, 0, 'h' },
                                          { 0, 0, 0, 0 } };
    const char *path = NULL, *out = NULL, *emit = "csv", *prefix = "zmp_tab";
    const char *speeds_s = "5:45:0.5", *hor_s = "0:1.5:0.01";
    int lag = 0, o;
    optind = 1;
    while ((o = getopt_long(argc, argv, "ho:", opts, NULL)) != -1) {
        switch (o) {
        case OPT_VEHICLE: path = optarg; break;
        case OPT_SPEEDS: speeds_s = optarg; break;
        case OPT_HORIZONS: hor_s = optarg; break;
        case OPT_EMIT: emit = optarg; break;
        case OPT_PREFIX: prefix = optarg; break;
        case OPT_LAG: lag = 1; break;
        case 'o': out = optarg; break;
        case 'h': table_help(stdout); return 0;
        default: return cli_usage_error("table", "bad option");
        }
    }
    static cli_list speeds, hors;
    if (cli_list_parse("table", "--speeds", speeds_s, &speeds) ||
        cli_list_parse("table", "--horizons", hor_s, &hors))
        return 2;
    zmp_vehicle v;
    if (cli_vehicle("table", path, &v))
        return 1;
    const zmp_model_kind kind = cli_model_kind(lag, 0);

    if (!strcmp(emit, "c")) {
        if (!out)
            return cli_usage_error("table", "--emit c needs -o PATH");
        if (!cli_c_identifier(prefix))
            return cli_usage_error("table",
                                   "--prefix: '%s' is not a C identifier (a letter, "
                                   "then letters, digits or _, at most 48)",
                                   prefix);
        const char *slash = strrchr(out, '/');
        if (!cli_plain_file_name(slash ? slash + 1 : out))
            return cli_usage_error("table",
                                   "-o: the file name of '%s' must be letters, digits "
                                   "and . _ - + (it goes into #include)",
                                   out);
        if (speeds.n < 2)
            return cli_usage_error("table", "--emit c needs at least two speeds");
        zmp_table_config cfg;
        zmp_table_config_default(&cfg);
        cfg.kind = kind;
        grid_from_list(&speeds, &cfg.speeds);
        grid_from_list(&hors, &cfg.horizons);
        zmp_table t;
        int rc = zmp_table_build(&v, &cfg, &t);
        if (rc)
            return cli_error("table", "building the table: %s", zmp_strerror(rc));
        char base[1024], cpath[1040], hpath[1040];
        snprintf(base, sizeof base, "%s", out);
        size_t bl = strlen(base);
        if (bl > 2 && base[bl - 2] == '.' && (base[bl - 1] == 'c' || base[bl - 1] == 'h'))
            base[bl - 2] = '\0';
        snprintf(cpath, sizeof cpath, "%s.c", base);
        snprintf(hpath, sizeof hpath, "%s.h", base);
        const char *hname = strrchr(hpath, '/') ? strrchr(hpath, '/') + 1 : hpath;
        /* Both files appear whole or not at all: written under temporary
         * names, renamed once both are complete. */
        cli_out fc, fh;
        const size_t bytes = t.bytes;
        if (cli_out_open("table", cpath, &fc)) {
            zmp_table_free(&t);
            return 1;
        }
        if (cli_out_open("table", hpath, &fh)) {
            cli_out_abort(&fc);
            zmp_table_free(&t);
            return 1;
        }
        rc = zmp_codegen_c(&t, &v, prefix, fc.f, fh.f, hname);
        zmp_table_free(&t);
        if (rc) {
            cli_out_abort(&fc);
            cli_out_abort(&fh);
            return cli_error("table", "writing C: %s", zmp_strerror(rc));
        }
        if (cli_out_commit("table", &fc)) {
            cli_out_abort(&fh);
            return 1;
        }
        if (cli_out_commit("table", &fh))
            return 1;
        fprintf(stderr, "zmp table: wrote %s and %s (%zu bytes of table data)\n", cpath, hpath,
                bytes);
        return 0;
    }
    if (strcmp(emit, "csv"))
        return cli_usage_error("table", "--emit is csv or c, not '%s'", emit);

    cli_out co = { stdout, "", "" };
    if (out && cli_out_open("table", out, &co))
        return 1;
    FILE *f = co.f;
    const int nx = kind == ZMP_MODEL_ROLL_LAG ? ZMP_NX_LAG : ZMP_NX;
    fprintf(f, "speed_mps,horizon_s");
    for (int i = 0; i < nx; i++)
        fprintf(f, ",kx_%d", i);
    fprintf(f, ",ku_0,ku_1\n");
    for (int s = 0; s < speeds.n; s++) {
        zmp_model m;
        int rc = zmp_model_build(&v, kind, speeds.v[s], &m);
        if (rc) {
            if (out)
                cli_out_abort(&co);
            return cli_error("table", "model at %g m/s: %s", speeds.v[s], zmp_strerror(rc));
        }
        for (int h = 0; h < hors.n; h++) {
            zmp_rows r;
            rc = zmp_preview_rows(&m, hors.v[h], ZMP_BP_EXACT, &r);
            if (rc) {
                if (out)
                    cli_out_abort(&co);
                return cli_error("table", "rows at T = %g s: %s", hors.v[h], zmp_strerror(rc));
            }
            fprintf(f, "%.10g,%.10g", speeds.v[s], hors.v[h]);
            for (int i = 0; i < nx; i++)
                fprintf(f, ",%.17g", r.kx[i]);
            fprintf(f, ",%.17g,%.17g\n", r.ku[0], r.ku[1]);
        }
    }
    return out ? cli_out_commit("table", &co) : 0;
}

/* ---- bode ------------------------------------------------------------- */

static void bode_help(FILE *f)
{
    fprintf(f, "usage: zmp bode --vehicle FILE --speed U --preview T [--from HZ] [--to HZ]\n"
               "                [--points N] [--format csv|text] [--tire-lag]\n"
               "\n"
               "Frequency response from road-wheel angle to normalised current and previewed\n"
               "yZMP (per rad), the paper's Fig. 9, at log-spaced frequencies.\n"
               "CSV columns: freq_hz,mag_now,phase_now_deg,mag_preview,phase_preview_deg\n"
               "\n"
               "  --from HZ, --to HZ   range (default 0.05 to 5)\n"
               "  --points N           number of frequencies (default 100)\n"
               "\n"
               "example:\n"
               "  zmp bode --vehicle vehicles/gmc2500-1989.ini --speed 26.8 --preview 0.33\n");
}

int cmd_bode(int argc, char **argv)
{
    static const struct option opts[] = { { "vehicle", required_argument, 0, OPT_VEHICLE },
                                          { "speed", required_argument, 0, OPT_SPEED },
                                          { "preview", required_argument, 0, OPT_PREVIEW },
                                          { "from", required_argument, 0, OPT_FROM },
                                          { "to", required_argument, 0, OPT_TO },
                                          { "points", required_argument, 0, OPT_POINTS },
                                          { "format", required_argument, 0, OPT_FORMAT },
                                          { "tire-lag", no_argument, 0, OPT_LAG },
                                          { "help", no_argument, 0, 'h' },
                                          { 0, 0, 0, 0 } };
    const char *path = NULL, *format = "csv";
    double U = 26.8, T = 0.33, f0 = 0.05, f1 = 5.0;
    int points = 100, lag = 0, o;
    optind = 1;
    while ((o = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (o) {
        case OPT_VEHICLE: path = optarg; break;
        case OPT_SPEED:
            if (cli_number("bode", "--speed", optarg, &U))
                return 2;
            break;
        case OPT_PREVIEW:
            if (cli_number("bode", "--preview", optarg, &T))
                return 2;
            break;
        case OPT_FROM:
            if (cli_number("bode", "--from", optarg, &f0))
                return 2;
            break;
        case OPT_TO:
            if (cli_number("bode", "--to", optarg, &f1))
                return 2;
            break;
        case OPT_POINTS:
            if (cli_int("bode", "--points", optarg, &points))
                return 2;
            break;
        case OPT_FORMAT: format = optarg; break;
        case OPT_LAG: lag = 1; break;
        case 'h': bode_help(stdout); return 0;
        default: return cli_usage_error("bode", "bad option");
        }
    }
    if (!(f0 > 0.0 && f1 > f0) || points < 2 || points > CLI_MAX_LIST || !(T >= 0.0))
        return cli_usage_error("bode", "need 0 < --from < --to, --points >= 2, --preview >= 0");
    const int csv = !strcmp(format, "csv");
    if (!csv && strcmp(format, "text"))
        return cli_usage_error("bode", "--format is csv or text");
    zmp_vehicle v;
    if (cli_vehicle("bode", path, &v))
        return 1;
    zmp_model m;
    int rc = zmp_model_build(&v, cli_model_kind(lag, 0), U, &m);
    if (rc)
        return cli_error("bode", "model: %s", zmp_strerror(rc));
    static double fr[CLI_MAX_LIST], mn[CLI_MAX_LIST], pn[CLI_MAX_LIST], mp[CLI_MAX_LIST],
        pp[CLI_MAX_LIST];
    for (int i = 0; i < points; i++)
        fr[i] = f0 * pow(f1 / f0, (double)i / (points - 1));
    if ((rc = zmp_bode(&m, 0.0, fr, (size_t)points, mn, pn)) ||
        (rc = zmp_bode(&m, T, fr, (size_t)points, mp, pp)))
        return cli_error("bode", "%s", zmp_strerror(rc));
    if (csv)
        printf("freq_hz,mag_now,phase_now_deg,mag_preview,phase_preview_deg\n");
    else
        printf("%10s %12s %10s %12s %10s\n", "freq_hz", "now_dB", "now_deg", "preview_dB",
               "prev_deg");
    for (int i = 0; i < points; i++) {
        if (csv)
            printf("%.6g,%.10g,%.6f,%.10g,%.6f\n", fr[i], mn[i], pn[i] / CLI_DEG, mp[i],
                   pp[i] / CLI_DEG);
        else
            printf("%10.4f %12.3f %10.2f %12.3f %10.2f\n", fr[i], 20 * log10(mn[i]),
                   pn[i] / CLI_DEG, 20 * log10(mp[i]), pp[i] / CLI_DEG);
    }
    return 0;
}
