# zmpd: the SocketCAN daemon, its DBC glue generated at build time, its
# cmocka tests, golden replay test, fuzzers and benchmark.
#
#   make                  builds $(O)/bin/zmpd
#   make check            check-daemon: cmocka suites + golden replay
#   make fuzz             libFuzzer targets, FUZZ_SECONDS each (clang)
#   make bench            bench-zmpd: replay throughput and peak RSS

# The project virtualenv (make deps) has cantools; else whatever is on PATH.
CANTOOLS ?= $(if $(wildcard $(CURDIR)/.venv/bin/cantools),$(CURDIR)/.venv/bin/cantools,cantools)
DBC      := dbc/zmp.dbc
ZMPD_GEN := $(O)/gen

# Authenticated frames: AES-128-CMAC from OpenSSL's libcrypto (headers from
# libssl-dev).  zmpd loads the library only when [secoc] is on
# (daemon/crypto.c); what calls libcrypto itself links it.
CRYPTO_LIBS := $(shell $(PKG_CONFIG) --libs libcrypto 2>/dev/null || echo -lcrypto)
DL_LIBS := -ldl

ZMPD_SRC := daemon/crc.c daemon/frames.c daemon/binding.c daemon/trust.c daemon/plausibility.c daemon/authority.c \
            daemon/bus.c daemon/log.c daemon/config.c daemon/monitor.c daemon/tables.c daemon/app.c daemon/sandbox.c \
            daemon/crypto.c daemon/secoc.c daemon/secoc_files.c daemon/auth.c
ZMPD_OBJ := $(patsubst %.c,$(O)/obj/%.o,$(ZMPD_SRC))
ZMPD_MAIN_OBJ := $(O)/obj/daemon/zmpd.o
ZMPD_GEN_OBJ := $(O)/obj/gen/zmp_dbc.o $(O)/obj/gen/zmp_bind_default.o
ZMPD_BINDING := bindings/zmp.bind.ini
ZMPD_VEH_OBJ := $(O)/obj/gen/zmp_dbc_vehicle.o
ZMPD := $(O)/bin/zmpd

BUILD_TARGETS += $(ZMPD)
CHECK_TARGETS += check-daemon
BENCH_TARGETS += bench-zmpd
INSTALL_TARGETS += install-zmpd

# ---- code generated from the DBC -------------------------------------------
# Generated at build time, never committed: the cantools banner (version,
# date) would churn every diff.  --use-round: encoders round to the nearest
# raw value like cantools' Python encoder does.
# One run writes both files (a grouped target: neither is ever "older").
# $(call dbc_c_source,NODE,NAME): NAME.c and NAME.h in the target's
# directory, the pack/unpack code NODE needs.
dbc_c_source = @mkdir -p $(@D) && \
    $(CANTOOLS) generate_c_source --node $1 --database-name $2 --use-round -o $(@D) $(DBC) && \
    touch $(@D)/$2.c $(@D)/$2.h
$(ZMPD_GEN)/zmp_dbc.c $(ZMPD_GEN)/zmp_dbc.h &: $(DBC)
	$(call dbc_c_source,ZMPD,zmp_dbc)

# The limits of every signal, which cantools' encoders do not apply: the
# encoders in frames.c saturate to them.  A pattern rule: the fuzzers'
# gen/ directory gets its copy from the same rule.
%/zmp_dbc_limits.h: $(DBC) dbc/gen_limits.py
	@mkdir -p $(@D)
	$(PYTHON) dbc/gen_limits.py $< zmp_dbc > $@.tmp && mv $@.tmp $@

# The secured (CAN FD) variant of the contract, for cantools: generated,
# so that it always follows zmp.dbc.
ZMPD_SECOC_DBC := $(O)/dbc/zmp-secoc.dbc
BUILD_TARGETS += $(ZMPD_SECOC_DBC)
$(ZMPD_SECOC_DBC): $(DBC) dbc/gen_secoc_dbc.py
	@mkdir -p $(@D)
	$(PYTHON) dbc/gen_secoc_dbc.py $< > $@.tmp && mv $@.tmp $@

# The default binding: the committed bindings/zmp.bind.ini, compiled in.
$(ZMPD_GEN)/zmp_bind_default.c: $(ZMPD_BINDING) bindings/embed.py
	@mkdir -p $(@D)
	$(PYTHON) bindings/embed.py $< > $@.tmp && mv $@.tmp $@

# The other side of the bus, for the tests and the log generator.
$(ZMPD_GEN)/vehicle/zmp_dbc_vehicle.c $(ZMPD_GEN)/vehicle/zmp_dbc_vehicle.h &: $(DBC)
	$(call dbc_c_source,VEHICLE,zmp_dbc_vehicle)

ZMPD_GEN_CFLAGS = $(CPPFLAGS) -std=c11 -Wall -Wextra -Wpedantic -Werror $(SAN_FLAGS) $(CFLAGS)

$(O)/obj/gen/zmp_dbc.o: $(ZMPD_GEN)/zmp_dbc.c $(ZMPD_GEN)/zmp_dbc.h
	@mkdir -p $(@D)
	$(CC) $(ZMPD_GEN_CFLAGS) -fPIC -c -o $@ $<
$(O)/obj/gen/zmp_bind_default.o: $(ZMPD_GEN)/zmp_bind_default.c
	@mkdir -p $(@D)
	$(CC) $(ZMPD_GEN_CFLAGS) -fPIC -c -o $@ $<
$(ZMPD_VEH_OBJ): $(ZMPD_GEN)/vehicle/zmp_dbc_vehicle.c $(ZMPD_GEN)/vehicle/zmp_dbc_vehicle.h
	@mkdir -p $(@D)
	$(CC) $(ZMPD_GEN_CFLAGS) -fPIC -c -o $@ $<

# The install directories (default vehicle, config directory) come from
# paths.h, so these objects rebuild when PREFIX changes (-MMD records it).
$(ZMPD_OBJ) $(ZMPD_MAIN_OBJ): ALL_CFLAGS += -I$(ZMPD_GEN) -Idaemon -include $(ZMP_PATHS_H)
$(ZMPD_OBJ) $(ZMPD_MAIN_OBJ): | $(ZMPD_GEN)/zmp_dbc.h $(ZMPD_GEN)/zmp_dbc_limits.h

$(ZMPD): $(ZMPD_MAIN_OBJ) $(ZMPD_OBJ) $(ZMPD_GEN_OBJ) $(LIBZMP_A)
	@mkdir -p $(@D)
	$(CC) $(ALL_LDFLAGS) -o $@ $(ZMPD_MAIN_OBJ) $(ZMPD_OBJ) $(ZMPD_GEN_OBJ) $(LIBZMP_A) $(LIB_LIBS) $(ZMPD_LIBS) $(DL_LIBS)

# ---- tests ------------------------------------------------------------------
# The reload thread; libseccomp (LGPL-2.1, the daemon only) for the sandbox.
SECCOMP_LIBS := $(shell $(PKG_CONFIG) --libs libseccomp 2>/dev/null || echo -lseccomp)
ZMPD_LIBS := -pthread $(SECCOMP_LIBS)
CMOCKA_LIBS := $(shell $(PKG_CONFIG) --libs cmocka 2>/dev/null || echo -lcmocka)
ZMPD_TEST_DIR := $(O)/tests/daemon
ZMPD_TEST_CFLAGS := -I$(ZMPD_GEN) -I$(ZMPD_GEN)/vehicle -Idaemon -Itests/daemon \
    -DZMP_SRCDIR=\"$(CURDIR)\"
# The live loop's socket calls, replaced by the tests' fakes.
ZMPD_WRAP := -Wl,--wrap=socket,--wrap=bind,--wrap=setsockopt,--wrap=ioctl \
    -Wl,--wrap=if_nametoindex,--wrap=recvmmsg,--wrap=send

ZMPD_TEST_OBJ := $(O)/obj/tests/daemon/test_frames.o $(O)/obj/tests/daemon/test_zmpd.o \
    $(O)/obj/tests/daemon/test_pipeline.o $(O)/obj/tests/daemon/sim_frames.o \
    $(O)/obj/tests/daemon/zmpd_simlog.o \
    $(O)/obj/tests/daemon/bench_pipeline.o $(O)/obj/tests/daemon/test_binding.o \
    $(O)/obj/tests/daemon/test_attacks.o \
    $(O)/obj/tests/daemon/test_secoc.o $(O)/obj/tests/daemon/bench_secoc.o \
    $(O)/obj/tests/daemon/zmpd_fixture.o $(O)/obj/tests/daemon/plant_loop.o
$(ZMPD_TEST_OBJ): ALL_CFLAGS += $(ZMPD_TEST_CFLAGS)
$(ZMPD_TEST_OBJ): | $(ZMPD_GEN)/zmp_dbc.h $(ZMPD_GEN)/zmp_dbc_limits.h $(ZMPD_GEN)/vehicle/zmp_dbc_vehicle.h

ZMPD_SIM_OBJ := $(O)/obj/tests/daemon/sim_frames.o $(ZMPD_VEH_OBJ)
ZMPD_FIX_OBJ := $(O)/obj/tests/daemon/zmpd_fixture.o

$(ZMPD_TEST_DIR)/test_frames: $(O)/obj/tests/daemon/test_frames.o $(ZMPD_OBJ) $(O)/obj/tests/daemon/sim_frames.o \
        $(ZMPD_GEN_OBJ) $(ZMPD_VEH_OBJ) $(LIBZMP_A)
	@mkdir -p $(@D)
	$(CC) $(ALL_LDFLAGS) -o $@ $^ $(CMOCKA_LIBS) $(LIB_LIBS) $(ZMPD_LIBS) $(DL_LIBS)

$(ZMPD_TEST_DIR)/test_binding: $(O)/obj/tests/daemon/test_binding.o $(ZMPD_OBJ) \
        $(ZMPD_GEN_OBJ) $(LIBZMP_A)
	@mkdir -p $(@D)
	$(CC) $(ALL_LDFLAGS) -o $@ $^ $(CMOCKA_LIBS) $(LIB_LIBS) $(ZMPD_LIBS) $(DL_LIBS)

$(ZMPD_TEST_DIR)/test_zmpd: $(O)/obj/tests/daemon/test_zmpd.o $(ZMPD_OBJ) \
        $(ZMPD_GEN_OBJ) $(ZMPD_SIM_OBJ) $(LIBZMP_A)
	@mkdir -p $(@D)
	$(CC) $(ALL_LDFLAGS) $(ZMPD_WRAP) -o $@ $^ $(CMOCKA_LIBS) $(LIB_LIBS) $(ZMPD_LIBS) $(DL_LIBS)

$(ZMPD_TEST_DIR)/test_pipeline: $(O)/obj/tests/daemon/test_pipeline.o $(ZMPD_OBJ) \
        $(ZMPD_GEN_OBJ) $(ZMPD_SIM_OBJ) $(ZMPD_FIX_OBJ) $(O)/obj/tests/daemon/plant_loop.o \
        $(LIBZMP_A)
	@mkdir -p $(@D)
	$(CC) $(ALL_LDFLAGS) -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc -o $@ $^ $(CMOCKA_LIBS) $(LIB_LIBS) $(ZMPD_LIBS) $(DL_LIBS)

$(ZMPD_TEST_DIR)/test_attacks: $(O)/obj/tests/daemon/test_attacks.o $(ZMPD_OBJ) \
        $(ZMPD_GEN_OBJ) $(ZMPD_SIM_OBJ) $(ZMPD_FIX_OBJ) $(LIBZMP_A)
	@mkdir -p $(@D)
	$(CC) $(ALL_LDFLAGS) -o $@ $^ $(CMOCKA_LIBS) $(LIB_LIBS) $(ZMPD_LIBS) $(DL_LIBS)


# Links libcrypto itself: it counts the library's allocations.
$(ZMPD_TEST_DIR)/test_secoc: $(O)/obj/tests/daemon/test_secoc.o $(ZMPD_OBJ) \
        $(ZMPD_GEN_OBJ) $(ZMPD_SIM_OBJ) $(LIBZMP_A)
	@mkdir -p $(@D)
	$(CC) $(ALL_LDFLAGS) -o $@ $^ $(CMOCKA_LIBS) $(LIB_LIBS) $(DL_LIBS) $(CRYPTO_LIBS) $(ZMPD_LIBS)

# Writes candump -L logs of simulated manoeuvres (golden input, bench input).
ZMPD_SIMLOG := $(ZMPD_TEST_DIR)/zmpd-simlog
$(ZMPD_SIMLOG): $(O)/obj/tests/daemon/zmpd_simlog.o $(ZMPD_SIM_OBJ) \
        $(O)/obj/daemon/crc.o $(O)/obj/daemon/bus.o $(O)/obj/daemon/secoc.o \
        $(O)/obj/daemon/crypto.o $(LIBZMP_A)
	@mkdir -p $(@D)
	$(CC) $(ALL_LDFLAGS) -o $@ $^ $(LIB_LIBS) $(DL_LIBS)

ZMPD_TESTS := $(patsubst tests/daemon/%.c,$(ZMPD_TEST_DIR)/%,$(wildcard tests/daemon/test_*.c))


# Golden replay: committed input log of the paper's correction-#1 manoeuvre,
# committed expected output.  Regenerate both with `make golden-update`
# after an intended change, and say why in the commit.
ZMPD_GOLDEN := tests/daemon/golden
ZMPD_GOLDEN_ARGS := --vehicle vehicles/gmc2500-1989.ini --config $(ZMPD_GOLDEN)/zmpd.ini

.PHONY: check-daemon check-daemon-golden check-daemon-cli check-daemon-secoc golden-update
check-daemon: $(ZMPD_TESTS) check-daemon-golden check-daemon-cli check-daemon-secoc
	@set -e; for t in $(ZMPD_TESTS); do echo "== $$t"; $$t; done

check-daemon-golden: $(ZMPD) $(ZMP_CLI)
	@echo "== golden replay $(ZMPD_GOLDEN)/return.log"
	@mkdir -p $(ZMPD_TEST_DIR)
	$(ZMPD) $(ZMPD_GOLDEN_ARGS) --replay $(ZMPD_GOLDEN)/return.log \
	    -o $(ZMPD_TEST_DIR)/return.out 2>$(ZMPD_TEST_DIR)/return.err
	diff -u $(ZMPD_GOLDEN)/return.expected $(ZMPD_TEST_DIR)/return.out
	$(PYTHON) $(ZMPD_GOLDEN)/check_trigger.py $(ZMP_CLI) $(ZMPD_TEST_DIR)/return.out \
	    $(ZMPD_GOLDEN)/return.log vehicles/gmc2500-1989.ini 0.4

# The command line: help, version, and exit status 2 for usage errors.
check-daemon-cli: $(ZMPD)
	@echo "== zmpd command line"
	@mkdir -p $(ZMPD_TEST_DIR)
	@$(ZMPD) --version | grep -q '^zmpd [0-9]'
	@$(ZMPD) --help | grep -q 'Examples:'
	@set -e; for a in "--bogus" "--horizon 9" "--strategy counter-only" "--config /nonexistent.ini" \
	        "--output x.log" "extra-arg" "--log-level loud"; do \
	    rc=0; $(ZMPD) $$a >/dev/null 2>&1 || rc=$$?; \
	    if [ $$rc -ne 2 ]; then echo "zmpd $$a: exit $$rc, want 2"; exit 1; fi; \
	done
	@rc=0; $(ZMPD) --vehicle /nonexistent.ini --replay /dev/null 2>/dev/null || rc=$$?; \
	    if [ $$rc -ne 1 ]; then echo "zmpd with a missing vehicle: exit $$rc, want 1"; exit 1; fi
	@set -e; for a in "/tmp" "/dev/null"; do \
	    rc=0; $(ZMPD) $(ZMPD_GOLDEN_ARGS) --replay $$a >$(ZMPD_TEST_DIR)/cli.out 2>$(ZMPD_TEST_DIR)/cli.err || rc=$$?; \
	    if [ $$rc -ne 1 ] || [ -s $(ZMPD_TEST_DIR)/cli.out ] || ! [ -s $(ZMPD_TEST_DIR)/cli.err ]; then \
	        echo "zmpd --replay $$a: exit $$rc, want 1 with a message"; exit 1; fi; \
	done
	@rc=0; $(ZMPD) $(ZMPD_GOLDEN_ARGS) --replay - <&- 2>$(ZMPD_TEST_DIR)/cli.err >/dev/null || rc=$$?; \
	    if [ $$rc -ne 1 ] || ! grep -q 'stdin: cannot read' $(ZMPD_TEST_DIR)/cli.err; then \
	        echo "zmpd --replay - <&-: exit $$rc, want 1 with a message"; exit 1; fi
	@printf '(9223372035.900000) vcan0 101#4600000000000000\n(1.000000) vcan0 101#4600000000000000\n' | \
	    timeout 20 $(ZMPD) $(ZMPD_GOLDEN_ARGS) --replay - 2>$(ZMPD_TEST_DIR)/cli.err | head -c 100000 > $(ZMPD_TEST_DIR)/cli.out; \
	    grep -q '1 of 2 lines' $(ZMPD_TEST_DIR)/cli.err || { echo "zmpd: INT64-edge time not a counted bad line"; exit 1; }
	@echo "== zmpd --binding"
	@set -e; for b in bindings/zmp.bind.ini bindings/j1939-vdc.bind.ini; do \
	    rc=0; $(ZMPD) $(ZMPD_GOLDEN_ARGS) --binding $$b --replay $(ZMPD_GOLDEN)/return.log \
	        >/dev/null 2>&1 || rc=$$?; \
	    if [ $$rc -eq 2 ]; then echo "zmpd --binding $$b: refused"; exit 1; fi; \
	done
	@$(ZMPD) $(ZMPD_GOLDEN_ARGS) --binding bindings/zmp.bind.ini --replay $(ZMPD_GOLDEN)/return.log \
	    2>/dev/null | cmp -s - $(ZMPD_GOLDEN)/return.expected
	@printf '[binding]\nbogus = 1\n' > $(ZMPD_TEST_DIR)/bad.bind.ini; \
	    rc=0; $(ZMPD) --binding $(ZMPD_TEST_DIR)/bad.bind.ini --replay /dev/null 2>$(ZMPD_TEST_DIR)/bad.err || rc=$$?; \
	    if [ $$rc -ne 2 ] || ! grep -q 'bad.bind.ini:2: bogus: unknown key' $(ZMPD_TEST_DIR)/bad.err; then \
	        echo "zmpd with a bad binding: exit $$rc, want 2 and file:line: key: what"; cat $(ZMPD_TEST_DIR)/bad.err; exit 1; fi
	@# The brake strategy needs the binding's brake request id.
	@grep -v '^brake' bindings/zmp.bind.ini > $(ZMPD_TEST_DIR)/nobrake.bind.ini; \
	    rc=0; $(ZMPD) $(ZMPD_GOLDEN_ARGS) -s brake --binding $(ZMPD_TEST_DIR)/nobrake.bind.ini \
	        --replay $(ZMPD_GOLDEN)/return.log >/dev/null 2>$(ZMPD_TEST_DIR)/nobrake.err || rc=$$?; \
	    if [ $$rc -ne 2 ] || ! grep -q 'nobrake.bind.ini: \[output\]: brake: missing' $(ZMPD_TEST_DIR)/nobrake.err; then \
	        echo "zmpd -s brake without [output] brake: exit $$rc, want 2:"; cat $(ZMPD_TEST_DIR)/nobrake.err; exit 1; fi
	@# A config that is not a regular file is refused at once, naming it
	@# (/dev/zero was read for ever, a directory taken as an empty file).
	@set -e; for f in /dev/zero /tmp; do \
	    rc=0; timeout 20 $(ZMPD) -c $$f --replay /dev/null >/dev/null 2>$(ZMPD_TEST_DIR)/cfg.err || rc=$$?; \
	    if [ $$rc -ne 2 ] || ! grep -q "^zmpd: $$f: .*not a regular file" $(ZMPD_TEST_DIR)/cfg.err; then \
	        echo "zmpd -c $$f: exit $$rc, want 2 and a message naming it:"; cat $(ZMPD_TEST_DIR)/cfg.err; exit 1; fi; \
	done
	@# Every option is applied, however many: the 17th used to be dropped.
	@rc=0; $(ZMPD) $(ZMPD_GOLDEN_ARGS) $$(for i in $$(seq 16); do printf -- '-H 0.4 '; done) -H 9 \
	    --replay /dev/null >/dev/null 2>$(ZMPD_TEST_DIR)/opt.err || rc=$$?; \
	    if [ $$rc -ne 2 ] || ! grep -q 'horizon: 9 outside' $(ZMPD_TEST_DIR)/opt.err; then \
	        echo "zmpd with a bad 17th option: exit $$rc, want 2:"; cat $(ZMPD_TEST_DIR)/opt.err; exit 1; fi

# Authenticated frames between processes: Python signs, zmpd verifies and
# signs, Python verifies; a bad MAC and a readable key file.
# (libzmp.so for the Python side: python.mk's PY_LIB, named here because
# this file is read first.)
check-daemon-secoc: $(ZMPD) build/lib/libzmp.so
	@echo "== zmpd --replay with [secoc]"
	@$(PY_ENV) $(PYTHON) tests/daemon/check_secoc_replay.py $(ZMPD) vehicles/gmc2500-1989.ini

golden-update: $(ZMPD) $(ZMPD_SIMLOG)
	$(ZMPD_SIMLOG) --vehicle vehicles/gmc2500-1989.ini > $(ZMPD_GOLDEN)/return.log
	$(ZMPD) $(ZMPD_GOLDEN_ARGS) --replay $(ZMPD_GOLDEN)/return.log -o $(ZMPD_GOLDEN)/return.expected

# Pack/unpack vectors from cantools' Python encoder: independent of the C
# code under test.  The header is committed with its generator.
.PHONY: daemon-vectors bind-vectors
daemon-vectors:
	$(PYTHON) tests/daemon/gen_vectors.py $(DBC) > tests/daemon/vectors.h
bind-vectors:
	$(PYTHON) tests/daemon/gen_bind_vectors.py > tests/daemon/bind_vectors.h

# ---- fuzzing -----------------------------------------------------------------
# FUZZ_CC, FUZZ_SAN and FUZZ_SECONDS: the top Makefile.
FUZZ_DIR := build/fuzz
FUZZ_FLAGS := -std=c11 -g -O1 $(FUZZ_SAN) -Ilib/include -Idaemon -Itests/daemon -I$(FUZZ_DIR)/gen
FUZZ_TARGETS := fuzz_logline fuzz_frame fuzz_monitor fuzz_binding fuzz_config fuzz_secoc

# The headers come with the source: frames.c includes both.
$(FUZZ_DIR)/gen/zmp_dbc.c $(FUZZ_DIR)/gen/zmp_dbc.h &: $(DBC) $(FUZZ_DIR)/gen/zmp_dbc_limits.h
	$(call dbc_c_source,ZMPD,zmp_dbc)
$(FUZZ_DIR)/gen/zmp_bind_default.c: $(ZMPD_BINDING) bindings/embed.py
	@mkdir -p $(@D)
	$(PYTHON) bindings/embed.py $< > $@
FUZZ_BIND := daemon/binding.c $(FUZZ_DIR)/gen/zmp_bind_default.c

$(FUZZ_DIR)/fuzz_logline: tests/fuzz/fuzz_logline.c daemon/bus.c daemon/crc.c daemon/frames.c $(FUZZ_DIR)/gen/zmp_dbc.c $(FUZZ_BIND)
	$(FUZZ_CC) $(FUZZ_FLAGS) -o $@ $^ -lm
$(FUZZ_DIR)/fuzz_frame: tests/fuzz/fuzz_frame.c daemon/frames.c daemon/crc.c $(FUZZ_DIR)/gen/zmp_dbc.c $(FUZZ_BIND)
	$(FUZZ_CC) $(FUZZ_FLAGS) -o $@ $^ -lm
$(FUZZ_DIR)/fuzz_binding: tests/fuzz/fuzz_binding.c daemon/frames.c daemon/crc.c $(FUZZ_DIR)/gen/zmp_dbc.c $(FUZZ_BIND)
	$(FUZZ_CC) $(FUZZ_FLAGS) -o $@ $^ -lm

$(FUZZ_DIR)/fuzz_secoc: tests/fuzz/fuzz_secoc.c daemon/secoc.c daemon/crypto.c $(FUZZ_DIR)/gen/zmp_dbc.c
	$(FUZZ_CC) $(FUZZ_FLAGS) -o $@ $^ $(CRYPTO_LIBS) $(DL_LIBS)

FUZZ_ZMPD_SRC := daemon/frames.c daemon/trust.c daemon/plausibility.c daemon/authority.c daemon/crc.c daemon/log.c \
    daemon/config.c daemon/monitor.c daemon/tables.c daemon/crypto.c daemon/secoc.c daemon/secoc_files.c daemon/auth.c
# The MPC's solver is left out of the coverage feedback (tests/fuzz/coverage-ignore.txt).
$(FUZZ_DIR)/fuzz_monitor: tests/fuzz/fuzz_monitor.c tests/daemon/zmpd_fixture.c $(FUZZ_ZMPD_SRC) $(FUZZ_DIR)/gen/zmp_dbc.c $(FUZZ_BIND) $(LIB_SRC) $(OSQP_SRC) \
        tests/fuzz/coverage-ignore.txt
	$(FUZZ_CC) $(FUZZ_FLAGS) $(OSQP_INC) -I$(OSQP_GEN)/inc/private -DZMP_SRCDIR=\"$(CURDIR)\" \
	    -fsanitize-coverage-ignorelist=tests/fuzz/coverage-ignore.txt \
	    -o $@ $(filter %.c,$^) $(INIH_LIBS) $(DL_LIBS) -lm

# The config file through the shared line reader (lib/inifile.c).
$(FUZZ_DIR)/fuzz_config: tests/fuzz/fuzz_config.c daemon/config.c daemon/log.c daemon/frames.c daemon/crc.c \
        daemon/trust.c daemon/plausibility.c daemon/auth.c daemon/secoc.c daemon/secoc_files.c daemon/crypto.c \
        $(FUZZ_DIR)/gen/zmp_dbc.c $(FUZZ_BIND) $(LIB_SRC) $(OSQP_SRC)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) $(OSQP_INC) -I$(OSQP_GEN)/inc/private -o $@ $^ $(INIH_LIBS) $(DL_LIBS) -lm

.PHONY: fuzz
fuzz: $(addprefix $(FUZZ_DIR)/,$(FUZZ_TARGETS))
	@set -e; for t in $(FUZZ_TARGETS); do \
	    mkdir -p $(FUZZ_DIR)/corpus/$$t; \
	    echo "== $$t for $(FUZZ_SECONDS) s"; \
	    rc=0; $(FUZZ_DIR)/$$t -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 \
	        -artifact_prefix=$(FUZZ_DIR)/$$t- $(FUZZ_DIR)/corpus/$$t tests/fuzz/corpus/$$t \
	        > $(FUZZ_DIR)/$$t.out 2>&1 || rc=$$?; \
	    grep -E '^(Done|stat::number_of_executed_units|stat::peak_rss_mb)' $(FUZZ_DIR)/$$t.out || true; \
	    if [ $$rc -ne 0 ]; then tail -n 40 $(FUZZ_DIR)/$$t.out; exit $$rc; fi; \
	done

# ---- benchmark ---------------------------------------------------------------
# Offline throughput of the full pipeline and peak RSS.  The log is
# generated once (about 2.6 million frames of repeated manoeuvres).
ZMPD_BENCH_LOG := $(O)/bench/zmpd-bench.log
BENCH_REPEAT ?= 1000

$(ZMPD_BENCH_LOG): $(ZMPD_SIMLOG)
	@mkdir -p $(@D)
	$(ZMPD_SIMLOG) --vehicle vehicles/gmc2500-1989.ini --repeat $(BENCH_REPEAT) > $@

$(ZMPD_TEST_DIR)/bench_pipeline: $(O)/obj/tests/daemon/bench_pipeline.o $(ZMPD_OBJ) \
        $(ZMPD_GEN_OBJ) $(ZMPD_SIM_OBJ) $(ZMPD_FIX_OBJ) $(LIBZMP_A)
	@mkdir -p $(@D)
	$(CC) $(ALL_LDFLAGS) -o $@ $^ $(LIB_LIBS) $(ZMPD_LIBS) $(DL_LIBS)

BENCH_BINS += $(ZMPD_TEST_DIR)/bench_pipeline $(ZMPD_TEST_DIR)/bench_secoc
$(ZMPD_TEST_DIR)/bench_secoc: $(O)/obj/tests/daemon/bench_secoc.o $(ZMPD_OBJ) \
        $(ZMPD_GEN_OBJ) $(ZMPD_SIM_OBJ) $(ZMPD_FIX_OBJ) $(LIBZMP_A)
	@mkdir -p $(@D)
	$(CC) $(ALL_LDFLAGS) -o $@ $^ $(LIB_LIBS) $(ZMPD_LIBS) $(DL_LIBS)

# The same log with every input secured ([secoc] inputs+outputs), its key
# file (mode 0600) and zmpd settings: throughput with authentication on.
ZMPD_BENCH_KEYS := $(O)/bench/secoc.keys
ZMPD_BENCH_SECOC_LOG := $(O)/bench/zmpd-bench-secoc.log
ZMPD_BENCH_SECOC_INI := $(O)/bench/zmpd-secoc.ini
$(ZMPD_BENCH_KEYS):
	@mkdir -p $(@D)
	@umask 077; printf '1 3a1f5c0e9b7d2468ace013579bdf0246\n2 c0ffee00112233445566778899aabbcc\n' > $@
	@chmod 600 $@
$(ZMPD_BENCH_SECOC_INI): $(ZMPD_BENCH_KEYS) $(ZMPD_GOLDEN)/zmpd.ini
	@{ cat $(ZMPD_GOLDEN)/zmpd.ini; printf '\n[secoc]\nmode = inputs+outputs\nkey_file = %s\n' \
	    "$(CURDIR)/$(ZMPD_BENCH_KEYS)"; } > $@
$(ZMPD_BENCH_SECOC_LOG): $(ZMPD_SIMLOG)
	@mkdir -p $(@D)
	$(ZMPD_SIMLOG) --vehicle vehicles/gmc2500-1989.ini --repeat $(BENCH_REPEAT) \
	    --secoc-key c0ffee00112233445566778899aabbcc > $@

.PHONY: bench-zmpd
bench-zmpd: $(ZMPD) $(ZMPD_BENCH_LOG) $(ZMPD_TEST_DIR)/bench_pipeline \
        $(ZMPD_TEST_DIR)/bench_secoc $(ZMPD_BENCH_SECOC_LOG) $(ZMPD_BENCH_SECOC_INI)
	@sh tests/daemon/bench.sh $(ZMPD) $(ZMPD_BENCH_LOG) $(ZMPD_GOLDEN_ARGS)
	@$(ZMPD_TEST_DIR)/bench_pipeline vehicles/gmc2500-1989.ini
	@$(ZMPD_TEST_DIR)/bench_secoc vehicles/gmc2500-1989.ini $(ZMPD_BENCH_KEYS)
	@echo "with [secoc] mode = inputs+outputs (every input verified, every output signed):"
	@sh tests/daemon/bench.sh $(ZMPD) $(ZMPD_BENCH_SECOC_LOG) --vehicle vehicles/gmc2500-1989.ini \
	    --config $(ZMPD_BENCH_SECOC_INI)

# ---- install -----------------------------------------------------------------
# zmpd in SBINDIR (a daemon), its units, the commented default config in
# ZMP_CONFDIR (never overwritten: it is the admin's file once installed; the
# same text stays in the docs as zmpd.ini.example), the DBC and vehicles.
ZMPD_UNITS := $(O)/daemon/zmpd.service $(O)/daemon/zmpd@.service
ZMPD_INI   := $(O)/daemon/zmpd.ini
BUILD_TARGETS += $(ZMPD_UNITS) $(ZMPD_INI)
UNINSTALL_TARGETS += uninstall-zmpd

$(O)/daemon/%: daemon/% $(ZMP_PATHS_H)
	@mkdir -p $(@D)
	$(SUBST) $< > $@

.PHONY: install-zmpd uninstall-zmpd
install-zmpd: $(ZMPD) $(ZMPD_UNITS) $(ZMPD_INI) $(ZMPD_SECOC_DBC)
	install -d $(DESTDIR)$(SBINDIR) $(DESTDIR)$(SYSTEMDUNITDIR) $(DESTDIR)$(ZMP_CONFDIR) \
	    $(DESTDIR)$(ZMP_DATADIR)/vehicles $(DESTDIR)$(DOCDIR)/examples
	install -m 755 $(ZMPD) $(DESTDIR)$(SBINDIR)/zmpd
	install -m 644 $(ZMPD_UNITS) $(DESTDIR)$(SYSTEMDUNITDIR)/
	[ -e $(DESTDIR)$(ZMP_CONFDIR)/zmpd.ini ] || install -m 644 $(ZMPD_INI) $(DESTDIR)$(ZMP_CONFDIR)/zmpd.ini
	install -m 644 $(ZMPD_INI) $(DESTDIR)$(DOCDIR)/examples/zmpd.ini.example
	install -m 644 daemon/80-can0.network $(DESTDIR)$(DOCDIR)/examples/
	install -m 644 $(DBC) $(DESTDIR)$(ZMP_DATADIR)/zmp.dbc
	install -d $(DESTDIR)$(ZMP_DATADIR)/bindings $(DESTDIR)$(ZMP_DATADIR)/dbc/vehicles
	install -m 644 bindings/*.bind.ini $(DESTDIR)$(ZMP_DATADIR)/bindings/
	install -m 644 dbc/j1939-vdc.dbc $(DESTDIR)$(ZMP_DATADIR)/dbc/
	install -m 644 dbc/vehicles/*.dbc $(DESTDIR)$(ZMP_DATADIR)/dbc/vehicles/
	install -m 644 $(ZMPD_SECOC_DBC) $(DESTDIR)$(ZMP_DATADIR)/zmp-secoc.dbc
	install -m 644 vehicles/*.ini $(DESTDIR)$(ZMP_DATADIR)/vehicles/
	install -m 644 daemon/README.md $(DESTDIR)$(DOCDIR)/zmpd.md

# The config in ZMP_CONFDIR stays unless it is the untouched default.
uninstall-zmpd:
	rm -f $(DESTDIR)$(SBINDIR)/zmpd $(DESTDIR)$(SYSTEMDUNITDIR)/zmpd.service \
	    $(DESTDIR)$(SYSTEMDUNITDIR)/zmpd@.service $(DESTDIR)$(DOCDIR)/examples/zmpd.ini.example \
	    $(DESTDIR)$(DOCDIR)/examples/80-can0.network $(DESTDIR)$(ZMP_DATADIR)/zmp.dbc $(DESTDIR)$(ZMP_DATADIR)/zmp-secoc.dbc \
	    $(DESTDIR)$(DOCDIR)/zmpd.md $(patsubst vehicles/%,$(DESTDIR)$(ZMP_DATADIR)/vehicles/%,$(wildcard vehicles/*.ini)) \
	    $(patsubst %,$(DESTDIR)$(ZMP_DATADIR)/%,$(wildcard bindings/*.bind.ini dbc/j1939-vdc.dbc dbc/vehicles/*.dbc))
	cmp -s $(ZMPD_INI) $(DESTDIR)$(ZMP_CONFDIR)/zmpd.ini && rm -f $(DESTDIR)$(ZMP_CONFDIR)/zmpd.ini || true
	-rmdir $(DESTDIR)$(ZMP_DATADIR)/vehicles $(DESTDIR)$(ZMP_DATADIR)/bindings \
	    $(DESTDIR)$(ZMP_DATADIR)/dbc/vehicles $(DESTDIR)$(ZMP_DATADIR)/dbc \
	    $(DESTDIR)$(ZMP_DATADIR) $(DESTDIR)$(DOCDIR)/examples \
	    $(DESTDIR)$(DOCDIR) $(DESTDIR)$(ZMP_CONFDIR) 2>/dev/null
