# Check unit tests: every tests/unit/test_*.c is its own program.
UNIT_SRC  := $(wildcard tests/unit/test_*.c)
UNIT_BINS := $(patsubst tests/unit/%.c,$(O)/tests/unit/%,$(UNIT_SRC))
CHECK_LIBS := $(shell $(PKG_CONFIG) --libs check 2>/dev/null || echo -lcheck -lsubunit -lrt -lpthread -lm)

CHECK_TARGETS += check-unit

$(O)/tests/unit/%: $(O)/obj/tests/unit/%.o $(LIBZMP_A)
	@mkdir -p $(@D)
	$(CC) $(ALL_LDFLAGS) -o $@ $< $(LIBZMP_A) $(CHECK_LIBS) $(LIB_LIBS)

# -Ilib: the unit tests may include the library's private headers
# (internal.h, linalg.h) and link libzmp.a, whose internals they reach;
# nothing else builds against them (libzmp.so exports only ZMP_API).
$(O)/obj/tests/unit/%.o: ALL_CFLAGS += -Ilib -Itests/data -DZMP_SRCDIR=\"$(CURDIR)\"
# Tests that count allocations (alloc_count.h): the observer's real-time
# step, the vehicle parser.
$(O)/tests/unit/test_observer $(O)/tests/unit/test_vehicle: \
    ALL_LDFLAGS += -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc

.PHONY: check-unit
check-unit: $(UNIT_BINS)
	@set -e; for t in $(UNIT_BINS); do echo "== $$t"; $$t; done

# Generated embedded table: emitted by the CLI, compiled alone with the
# strictest flags and no include path, then checked against the library.
CODEGEN_DIR := $(O)/tests/codegen
$(CODEGEN_DIR)/gmc_tab.c $(CODEGEN_DIR)/gmc_tab.h: $(ZMP_CLI) vehicles/gmc2500-1989.ini
	@mkdir -p $(CODEGEN_DIR)
	$(ZMP_CLI) table --vehicle vehicles/gmc2500-1989.ini --speeds 10:30:1 \
	    --horizons 0:1:0.05 --emit c --prefix gmc_tab -o $(CODEGEN_DIR)/gmc_tab

$(CODEGEN_DIR)/gmc_tab.o: $(CODEGEN_DIR)/gmc_tab.c $(CODEGEN_DIR)/gmc_tab.h
	$(CC) -std=c11 -Wall -Wextra -Wpedantic -Werror -ffreestanding $(SAN_FLAGS) $(CFLAGS) -c -o $@ $<

# A vehicle name written to close the comment and the string it goes into:
# the output must compile to nothing but the table (no symbol f).
$(CODEGEN_DIR)/hostile_tab.c $(CODEGEN_DIR)/hostile_tab.h: $(ZMP_CLI) tests/codegen/hostile.ini
	@mkdir -p $(CODEGEN_DIR)
	$(ZMP_CLI) table --vehicle tests/codegen/hostile.ini --speeds 10:12:1 \
	    --horizons 0:0.2:0.1 --emit c --prefix hostile_tab -o $(CODEGEN_DIR)/hostile_tab

$(CODEGEN_DIR)/hostile_tab.o: $(CODEGEN_DIR)/hostile_tab.c $(CODEGEN_DIR)/hostile_tab.h
	$(CC) -std=c11 -Wall -Wextra -Wpedantic -Werror -ffreestanding $(SAN_FLAGS) $(CFLAGS) -c -o $@ $<
	@if nm $@ | grep -qw 'f'; then echo "$@: the vehicle name became code"; rm -f $@; exit 1; fi

$(CODEGEN_DIR)/test_codegen: tests/codegen/test_codegen.c $(CODEGEN_DIR)/gmc_tab.o \
        $(CODEGEN_DIR)/hostile_tab.o $(LIBZMP_A)
	$(CC) $(ALL_CFLAGS) -I$(CODEGEN_DIR) -DZMP_SRCDIR=\"$(CURDIR)\" -o $@ $< \
	    $(CODEGEN_DIR)/gmc_tab.o $(CODEGEN_DIR)/hostile_tab.o $(LIBZMP_A) $(CHECK_LIBS) \
	    $(LIB_LIBS) $(ALL_LDFLAGS)

CHECK_TARGETS += check-codegen
.PHONY: check-codegen
check-codegen: $(CODEGEN_DIR)/test_codegen
	$(CODEGEN_DIR)/test_codegen

# test_mpc counts allocations on the MPC's decision path.
$(O)/tests/unit/test_mpc: ALL_LDFLAGS += -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc
