# zmp - top-level Makefile.  Plain conventions: make, make check, make bench,
# make install PREFIX=... DESTDIR=..., make clean.  Each part of the tree adds
# its rules in its own fragment (*.mk) included below.
#
# Switches: SANITIZE=1 (ASan+UBSan, objects under build/sanitize), WERROR=1.
# The user's CFLAGS, CPPFLAGS and LDFLAGS are respected, never replaced.

CC      ?= cc
CFLAGS  ?= -O2 -g
DESTDIR ?=
PYTHON  ?= $(CURDIR)/.venv/bin/python

# One version for the library, the programs and the Python wheel.
VERSION := $(shell cat VERSION)

# Install directories (GNU names).  Everything that embeds one of them is
# regenerated when it changes: $(O)/gen/paths.h below, and the .pc, units and
# example config made from it.  SYSCONFDIR is /etc for PREFIX=/usr,
# PREFIX/etc otherwise.
PREFIX     ?= /usr/local
BINDIR     ?= $(PREFIX)/bin
SBINDIR    ?= $(PREFIX)/sbin
LIBDIR     ?= $(PREFIX)/lib
INCLUDEDIR ?= $(PREFIX)/include
DATADIR    ?= $(PREFIX)/share
MANDIR     ?= $(DATADIR)/man
DOCDIR     ?= $(DATADIR)/doc/zmp
ifeq ($(PREFIX),/usr)
SYSCONFDIR ?= /etc
else
SYSCONFDIR ?= $(PREFIX)/etc
endif
SYSTEMDUNITDIR ?= $(PREFIX)/lib/systemd/system
ZMP_DATADIR := $(DATADIR)/zmp
ZMP_CONFDIR := $(SYSCONFDIR)/zmp

ifeq ($(SANITIZE),1)
O ?= build/sanitize
# float-cast-overflow is not in GCC's "undefined" group: a double from input
# cast to an integer out of range is undefined behaviour too.
SAN_FLAGS := -fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer \
    -fno-sanitize-recover=undefined,float-cast-overflow
else
O ?= build
SAN_FLAGS :=
endif

WARN := -Wall -Wextra -Wpedantic -Wshadow -Wstrict-prototypes -Wmissing-prototypes
ifeq ($(WERROR),1)
WARN += -Werror
endif

# Every part sees libzmp's installed (public) headers only; the library's
# private ones (lib/*.h) are for lib/ itself and for the unit tests, which
# reach internals through libzmp.a (tests/unit/unit.mk).
ZMP_CFLAGS  := -std=c11 $(WARN) $(SAN_FLAGS) -Ilib/include
ZMP_LDFLAGS := $(SAN_FLAGS)
ALL_CFLAGS   = $(CPPFLAGS) $(ZMP_CFLAGS) $(CFLAGS)
ALL_LDFLAGS  = $(ZMP_LDFLAGS) $(LDFLAGS)

PKG_CONFIG ?= pkg-config

# make fuzz: every fragment's libFuzzer targets, built with FUZZ_CC (libFuzzer
# is clang's) and FUZZ_SAN, and run FUZZ_SECONDS each.  UBSan must not
# recover, or the fuzzer never sees what it found.
FUZZ_CC      ?= clang
FUZZ_SECONDS ?= 60
FUZZ_SAN     := -fsanitize=address,undefined,float-cast-overflow,fuzzer \
    -fno-sanitize-recover=undefined,float-cast-overflow
# $(call fuzz_run,NAME,BINARY,MAX_LEN): one libFuzzer target for FUZZ_SECONDS
# on its seeds (tests/fuzz/corpus_NAME) and what it found before
# (build/fuzz/corpus_NAME); the log's last lines, its status the fuzzer's.
define fuzz_run
@mkdir -p build/fuzz/corpus_$(1)
@rc=0; $(2) -max_total_time=$(FUZZ_SECONDS) -max_len=$(3) -print_final_stats=1 \
    build/fuzz/corpus_$(1) tests/fuzz/corpus_$(1) > build/fuzz/$(1).log 2>&1 || rc=$$?; \
    tail -8 build/fuzz/$(1).log; exit $$rc
endef
INIH_LIBS  := $(shell $(PKG_CONFIG) --libs inih 2>/dev/null || echo -linih)

.PHONY: all check bench install uninstall clean deps
all:

BUILD_TARGETS :=
BENCH_BINS :=
CHECK_TARGETS :=
BENCH_TARGETS :=
INSTALL_TARGETS :=
UNINSTALL_TARGETS :=

# paths.h is rewritten only when its content changes, at parse time so that
# a make with nothing to do does nothing: objects that include it rebuild
# exactly when an install directory changed.
ZMP_PATHS_H := $(O)/gen/paths.h
ZMP_PATHS := /* Generated from the install directories of the Makefile: do not edit. */\n$\
\#define ZMP_PREFIX "$(PREFIX)"\n\#define ZMP_DATADIR "$(ZMP_DATADIR)"\n$\
\#define ZMPD_CONFIG_DIR "$(ZMP_CONFDIR)"\n$\
\#define ZMPD_DEFAULT_VEHICLE "$(ZMP_DATADIR)/vehicles/gmc2500-1989.ini"\n$\
/* $(BINDIR) $(SBINDIR) $(LIBDIR) $(INCLUDEDIR) $(MANDIR) $(DOCDIR) $(SYSTEMDUNITDIR) */\n
ifeq ($(filter clean,$(MAKECMDGOALS)),)
$(shell mkdir -p $(O)/gen && printf '$(ZMP_PATHS)' > $(ZMP_PATHS_H).tmp && \
    { cmp -s $(ZMP_PATHS_H).tmp $(ZMP_PATHS_H) && rm -f $(ZMP_PATHS_H).tmp || mv $(ZMP_PATHS_H).tmp $(ZMP_PATHS_H); })
endif

# Files with an install directory in them: @NAME@ replaced by its value.
SUBST = sed -e 's|@PREFIX@|$(PREFIX)|g' -e 's|@BINDIR@|$(BINDIR)|g' \
    -e 's|@SBINDIR@|$(SBINDIR)|g' -e 's|@LIBDIR@|$(LIBDIR)|g' \
    -e 's|@INCLUDEDIR@|$(INCLUDEDIR)|g' -e 's|@ZMP_DATADIR@|$(ZMP_DATADIR)|g' \
    -e 's|@ZMP_CONFDIR@|$(ZMP_CONFDIR)|g' -e 's|@DOCDIR@|$(DOCDIR)|g' \
    -e 's|@VERSION@|$(VERSION)|g'

include lib/lib.mk
include cli/cli.mk
include tests/unit/unit.mk
include tests/bench/bench.mk
include daemon/daemon.mk
include python/python.mk
include tools/vm/vm.mk
include python/paper.mk
include python/validate.mk
include tools/observer.mk
include bindings/bindings.mk
include tests/install/install.mk
include man/man.mk

# The house's C layout (.clang-format) on every hand-written C file; the
# test data and vectors that scripts generate keep their generators' layout.
CLANG_FORMAT ?= clang-format
FORMAT_SRC = $(filter-out tests/data/% %vectors.h,$(shell git ls-files '*.c' '*.h' 2>/dev/null || \
    find lib daemon tools tests dbc -name '*.[ch]'))
.PHONY: format check-format
format:
	$(CLANG_FORMAT) -i $(FORMAT_SRC)
check-format:
	@echo "== clang-format"
	@$(CLANG_FORMAT) --dry-run --Werror $(FORMAT_SRC)
ifneq ($(SANITIZE),1)
CHECK_TARGETS += check-format
endif

# make check builds the benches without running them (make bench does),
# so that a change cannot leave one that no longer compiles.
CHECK_TARGETS += check-bench-build
.PHONY: check-bench-build
check-bench-build: $(BENCH_BINS)

all: $(BUILD_TARGETS)

# Install what the build and the tests need (apt-get, the project's
# virtualenv).  Idempotent: a second run changes nothing.
deps:
	bash tools/deps.sh

# make check installs what the tests need first (skip with ZMP_NO_DEPS=1),
# then runs every suite.
check:
ifneq ($(ZMP_NO_DEPS),1)
	@$(MAKE) --no-print-directory deps
endif
	@$(MAKE) --no-print-directory check-run

.PHONY: check-run
check-run: $(CHECK_TARGETS)
	@echo "make check: all suites passed"

bench: $(BENCH_TARGETS)

install: $(INSTALL_TARGETS)

uninstall: $(UNINSTALL_TARGETS)

clean:
	rm -rf build

# Object rule shared by every C part: out-of-tree under $(O)/obj.
$(O)/obj/%.o: %.c
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) -fPIC -MMD -MP -c -o $@ $<

-include $(shell find $(O)/obj -name '*.d' 2>/dev/null)
