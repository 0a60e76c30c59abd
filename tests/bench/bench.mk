# make bench: the library's figures (the daemon and the bus add their own).
BENCH_LIB := $(O)/tests/bench/bench_lib
$(BENCH_LIB): $(O)/obj/tests/bench/bench_lib.o $(LIBZMP_A)
	@mkdir -p $(@D)
	$(CC) $(ALL_LDFLAGS) -o $@ $< $(LIBZMP_A) $(LIB_LIBS) -lpthread

BENCH_TARGETS += bench-lib
.PHONY: bench-lib
bench-lib: $(BENCH_LIB)
	$(BENCH_LIB) vehicles/gmc2500-1989.ini

# The MPC strategy: us per QP solve over the decisions of part of the
# paper's grid, at the paper's 0.34 s horizon (17 steps of 0.02 s).
BENCH_MPC := $(O)/tests/bench/bench_mpc
$(BENCH_MPC): $(O)/obj/tests/bench/bench_mpc.o $(LIBZMP_A)
	@mkdir -p $(@D)
	$(CC) $(ALL_LDFLAGS) -o $@ $< $(LIBZMP_A) $(LIB_LIBS)

BENCH_TARGETS += bench-mpc
BENCH_BINS += $(BENCH_LIB) $(BENCH_MPC)
.PHONY: bench-mpc
bench-mpc: $(BENCH_MPC)
	$(BENCH_MPC) vehicles/gmc2500-1989.ini 0.34

# make accuracy: expm / Van Loan error over the whole (U, T) range of issue 2
# against a 50-digit reference (slow: the reference is pure Python).
DUMP_PREVIEW := $(O)/tests/data/dump_preview
$(DUMP_PREVIEW): $(O)/obj/tests/data/dump_preview.o $(LIBZMP_A)
	@mkdir -p $(@D)
	$(CC) $(ALL_LDFLAGS) -o $@ $< $(LIBZMP_A) $(LIB_LIBS)
.PHONY: accuracy
accuracy: $(DUMP_PREVIEW)
	$(DUMP_PREVIEW) vehicles/gmc2500-1989.ini > $(O)/tests/data/preview_dump.txt
	$(PYTHON) tests/data/expm_accuracy.py $(O)/tests/data/preview_dump.txt
