# libzmp: static and shared library.
LIB_SRC := $(wildcard lib/*.c)
# lib/include/: the installed API (zmp.h with zmp_core.h and zmp_analysis.h);
# lib/*.h: private to the library (docs/architecture.md says which and why).
LIB_PUBLIC_H := lib/include/zmp.h lib/include/zmp_core.h lib/include/zmp_analysis.h
LIB_H := $(LIB_PUBLIC_H) $(wildcard lib/*.h)
LIB_OBJ := $(patsubst %.c,$(O)/obj/%.o,$(LIB_SRC))

# The MPC strategy's QP solver, generated at build time by OSQP's code
# generation (lib/mpc_codegen.py, the osqp package of python/requirements.txt)
# into build/gen/osqp: a build artefact, never committed, never edited, the
# same source for every build flavour.  OSQP is Apache-2.0.  Its files are
# compiled as they come: third-party code, built with the standard and the
# sanitizers but without our stricter warning set (-Wshadow,
# -Wmissing-prototypes and -Wpedantic are ours, not its).
OSQP_GEN := build/gen/osqp
OSQP_STAMP := $(OSQP_GEN)/zmp_mpc_layout.h
OSQP_NAMES := algebra_libs auxil csc_math csc_utils error kkt matrix osqp_api qdldl \
              qdldl_interface scaling util vector
OSQP_SLOTS := 0 1 2 3
# two families of workspaces: zmp_osqpN_ (strategy mpc) and zmp_osqpbN_
# (brake+steer, two inputs), one per slot each
OSQP_SRC := $(patsubst %,$(OSQP_GEN)/src/%.c,$(OSQP_NAMES)) \
            $(patsubst %,$(OSQP_GEN)/zmp_osqp%_workspace.c,$(OSQP_SLOTS)) \
            $(patsubst %,$(OSQP_GEN)/zmp_osqpb%_workspace.c,$(OSQP_SLOTS))
OSQP_OBJ := $(patsubst $(OSQP_GEN)/%.c,$(O)/obj/gen/osqp/%.o,$(OSQP_SRC))
OSQP_INC := -I$(OSQP_GEN) -I$(OSQP_GEN)/inc/public
OSQP_CFLAGS := -std=c11 $(SAN_FLAGS) $(OSQP_INC) -I$(OSQP_GEN)/inc/private -fvisibility=hidden
LIB_OBJ += $(OSQP_OBJ)

$(OSQP_STAMP): lib/mpc_codegen.py
	rm -rf $(OSQP_GEN).tmp
	$(PYTHON) lib/mpc_codegen.py $(OSQP_GEN).tmp --slots $(words $(OSQP_SLOTS))
	rm -rf $(OSQP_GEN) && mv $(OSQP_GEN).tmp $(OSQP_GEN)
# order-only: the stamp is written after them and must not make them out
# of date (make -q); a new generator still rebuilds every object below.
$(OSQP_SRC): | $(OSQP_STAMP)
	@test -f $@ || { echo "$@: not generated (osqp version?)"; exit 1; }

# lib.mk: OSQP_CFLAGS (its visibility among them) are written here.
$(O)/obj/gen/osqp/%.o: $(OSQP_GEN)/%.c $(OSQP_STAMP) lib/lib.mk
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(OSQP_CFLAGS) $(CFLAGS) -fPIC -MMD -MP -c -o $@ $<

$(O)/obj/lib/mpc.o: $(OSQP_STAMP)
$(O)/obj/lib/mpc.o: ZMP_CFLAGS += $(OSQP_INC)
# libzmp.so exports what the headers mark ZMP_API and nothing else: the
# private functions shared between lib/ files, and OSQP's, stay inside.
$(filter $(O)/obj/lib/%,$(LIB_OBJ)): ZMP_CFLAGS += -fvisibility=hidden
LIBZMP_A  := $(O)/lib/libzmp.a
# The shared library: real file libzmp.so.VERSION, SONAME libzmp.so.0 (the
# ABI, bumped on an incompatible change), libzmp.so for the linker.
ZMP_SOMAJOR := 0
LIBZMP_SONAME := libzmp.so.$(ZMP_SOMAJOR)
LIBZMP_SOREAL := libzmp.so.$(VERSION)
LIBZMP_SO := $(O)/lib/libzmp.so
LIB_LIBS  := $(INIH_LIBS) -lm
ZMP_PC    := $(O)/lib/pkgconfig/zmp.pc

# The public header carries the version for C users; VERSION is the one
# place it is changed, and the build refuses a header that disagrees.
ZMP_H_VERSION := $(shell sed -n 's/^\#define ZMP_VERSION "\(.*\)"/\1/p' lib/include/zmp_core.h)
ifneq ($(ZMP_H_VERSION),$(VERSION))
$(error lib/include/zmp_core.h says ZMP_VERSION "$(ZMP_H_VERSION)" but VERSION says $(VERSION): change both)
endif

BUILD_TARGETS += $(LIBZMP_A) $(LIBZMP_SO) $(ZMP_PC)
INSTALL_TARGETS += install-lib
UNINSTALL_TARGETS += uninstall-lib

$(LIBZMP_A): $(LIB_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	$(AR) rcs $@ $^

$(O)/lib/$(LIBZMP_SOREAL): $(LIB_OBJ)
	@mkdir -p $(@D)
	$(CC) -shared -Wl,-soname,$(LIBZMP_SONAME) $(ALL_LDFLAGS) -o $@ $^ $(LIB_LIBS)

$(LIBZMP_SO): $(O)/lib/$(LIBZMP_SOREAL)
	ln -sf $(LIBZMP_SOREAL) $(O)/lib/$(LIBZMP_SONAME)
	ln -sf $(LIBZMP_SONAME) $@

# Libs carries an rpath unless LIBDIR is one the loader searches anyway, so
# a program built with `pkg-config --libs zmp` runs without LD_LIBRARY_PATH.
ZMP_SYSTEM_LIBDIRS := /usr/lib /lib /usr/lib/$(shell $(CC) -print-multiarch 2>/dev/null)
ZMP_PC_RPATH := $(if $(filter $(LIBDIR),$(ZMP_SYSTEM_LIBDIRS)),,-Wl,-rpath,$${libdir})

$(ZMP_PC): lib/zmp.pc.in VERSION $(ZMP_PATHS_H)
	@mkdir -p $(@D)
	$(SUBST) -e 's|@RPATH@|$(ZMP_PC_RPATH)|g' $< > $@

.PHONY: install-lib uninstall-lib
install-lib: $(LIBZMP_A) $(LIBZMP_SO) $(ZMP_PC)
	install -d $(DESTDIR)$(LIBDIR)/pkgconfig $(DESTDIR)$(INCLUDEDIR)/zmp
	install -m 644 $(LIBZMP_A) $(DESTDIR)$(LIBDIR)/
	install -m 755 $(O)/lib/$(LIBZMP_SOREAL) $(DESTDIR)$(LIBDIR)/
	ln -sf $(LIBZMP_SOREAL) $(DESTDIR)$(LIBDIR)/$(LIBZMP_SONAME)
	ln -sf $(LIBZMP_SONAME) $(DESTDIR)$(LIBDIR)/libzmp.so
	install -m 644 $(LIB_PUBLIC_H) $(DESTDIR)$(INCLUDEDIR)/zmp/
	install -m 644 $(ZMP_PC) $(DESTDIR)$(LIBDIR)/pkgconfig/

uninstall-lib:
	rm -f $(DESTDIR)$(LIBDIR)/libzmp.a $(DESTDIR)$(LIBDIR)/$(LIBZMP_SOREAL) \
	    $(DESTDIR)$(LIBDIR)/$(LIBZMP_SONAME) $(DESTDIR)$(LIBDIR)/libzmp.so \
	    $(patsubst lib/include/%,$(DESTDIR)$(INCLUDEDIR)/zmp/%,$(LIB_PUBLIC_H)) \
	    $(DESTDIR)$(LIBDIR)/pkgconfig/zmp.pc
	-rmdir $(DESTDIR)$(INCLUDEDIR)/zmp 2>/dev/null

# libFuzzer target for the vehicle-file parser and its line reader
# (lib/inifile.c, shared with zmpd.ini), part of `make fuzz` (FUZZ_CC,
# FUZZ_SAN and FUZZ_SECONDS: the top Makefile).
LIB_FUZZ := build/fuzz/fuzz_vehicle
$(LIB_FUZZ): tests/fuzz/fuzz_vehicle.c $(LIB_SRC) $(OSQP_SRC) $(LIB_H)
	@mkdir -p $(@D)
	$(FUZZ_CC) -std=c11 -g -O1 $(FUZZ_SAN) -Ilib/include $(OSQP_INC) -I$(OSQP_GEN)/inc/private \
	    -o $@ tests/fuzz/fuzz_vehicle.c $(LIB_SRC) $(OSQP_SRC) $(INIH_LIBS) -lm

.PHONY: fuzz fuzz-vehicle
fuzz: fuzz-vehicle
fuzz-vehicle: $(LIB_FUZZ)
	$(call fuzz_run,vehicle,$(LIB_FUZZ),4096)
