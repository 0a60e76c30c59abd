/*
 * zmpd_fixture.c - zmpd's tables for a test, a bench or a fuzzer.
 */
#include <stdio.h>
#include "zmpd_fixture.h"

int zfix_tables(zmpd_config *c, const char *vehicle, zmpd_tables *t, const char *who)
{
    snprintf(c->vehicle, sizeof c->vehicle, "%s", vehicle);
    char err[600];
    if (zmpd_tables_build(t, c, err, sizeof err) == 0)
        return 0;
    fprintf(stderr, "%s: %s\n", who, err);
    return -1;
}
