/*
 * zmpd_fixture.h - zmpd's tables for a test, a bench or a fuzzer: one place
 * that sets the vehicle file, builds, and says why a build failed.
 */
#ifndef ZMPD_FIXTURE_H
#define ZMPD_FIXTURE_H

#include "tables.h"

/* The config c (the caller's settings) with its vehicle file set, and the
 * tables built from it: 0, or -1 with "who: why" on stderr (ALLOCATES). */
int zfix_tables(zmpd_config *c, const char *vehicle, zmpd_tables *t, const char *who);

#endif
