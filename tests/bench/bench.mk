# make bench: the library's figures (the daemon and the bus add their own).
BENCH_LIB := $(O)/tests/bench/bench_lib
$(BENCH_LIB): $(O)/obj/tests/bench/bench_lib.o $(LIBZMP_A)
	@mkdir -p $(@D)
	$(CC) $(ALL_LDFLAGS) -o $@ $< $(LIBZMP_A) $(LIB_LIBS) -lpthread

BENCH_TARGETS += bench-lib
.PHONY: bench-lib
bench-lib: $(BENCH_LIB)
	$(BENCH_LIB) vehicles/gmc2500-1989.ini
