# Check unit tests: every tests/unit/test_*.c is its own program.
UNIT_SRC  := $(wildcard tests/unit/test_*.c)
UNIT_BINS := $(patsubst tests/unit/%.c,$(O)/tests/unit/%,$(UNIT_SRC))
CHECK_LIBS := $(shell $(PKG_CONFIG) --libs check 2>/dev/null || echo -lcheck -lsubunit -lrt -lpthread -lm)

CHECK_TARGETS += check-unit

$(O)/tests/unit/%: $(O)/obj/tests/unit/%.o $(LIBZMP_A)
	@mkdir -p $(@D)
	$(CC) $(ALL_LDFLAGS) -o $@ $< $(LIBZMP_A) $(CHECK_LIBS) $(LIB_LIBS)

$(O)/obj/tests/unit/%.o: ALL_CFLAGS += -Itests/data -DZMP_SRCDIR=\"$(CURDIR)\"

.PHONY: check-unit
check-unit: $(UNIT_BINS)
	@set -e; for t in $(UNIT_BINS); do echo "== $$t"; $$t; done
