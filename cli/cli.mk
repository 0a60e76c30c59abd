# The analysis CLI `zmp`: one binary, one source file per subcommand group.
ZMP_CLI_SRC := $(wildcard cli/zmp*.c)
ZMP_CLI_OBJ := $(patsubst %.c,$(O)/obj/%.o,$(ZMP_CLI_SRC))
ZMP_CLI     := $(O)/bin/zmp

BUILD_TARGETS += $(ZMP_CLI)
INSTALL_TARGETS += install-cli
UNINSTALL_TARGETS += uninstall-cli

$(ZMP_CLI): $(ZMP_CLI_OBJ) $(LIBZMP_A)
	@mkdir -p $(@D)
	$(CC) $(ALL_LDFLAGS) -o $@ $(ZMP_CLI_OBJ) $(LIBZMP_A) $(LIB_LIBS) -lpthread

# Bad arguments refused with a message naming the option, outputs whole
# or absent (tests/cli/test_zmp_cli.sh).
CHECK_TARGETS += check-cli
.PHONY: check-cli
check-cli: $(ZMP_CLI)
	@echo "== zmp command line"
	bash tests/cli/test_zmp_cli.sh $(ZMP_CLI) $(O)/tests/cli

.PHONY: install-cli uninstall-cli
install-cli: $(ZMP_CLI)
	install -d $(DESTDIR)$(BINDIR)
	install -m 755 $(ZMP_CLI) $(DESTDIR)$(BINDIR)/zmp
uninstall-cli:
	rm -f $(DESTDIR)$(BINDIR)/zmp

# libFuzzer target for the sampled-series reader of `zmp sim --input` and the
# varying-speed simulation it feeds (clang), part of `make fuzz`.
INPUT_FUZZ := build/fuzz/fuzz_input
$(INPUT_FUZZ): tests/fuzz/fuzz_input.c cli/zmp_input.c cli/zmp_cli.h $(LIB_SRC) $(OSQP_SRC) $(LIB_H)
	@mkdir -p $(@D)
	$(FUZZ_CC) -std=c11 -g -O1 $(FUZZ_SAN) -Ilib/include -Icli $(OSQP_INC) -I$(OSQP_GEN)/inc/private \
	    -DZMP_SRCDIR=\"$(CURDIR)\" -o $@ tests/fuzz/fuzz_input.c cli/zmp_input.c \
	    $(LIB_SRC) $(OSQP_SRC) $(INIH_LIBS) -lm

.PHONY: fuzz fuzz-input
fuzz: fuzz-input
fuzz-input: $(INPUT_FUZZ)
	$(call fuzz_run,input,$(INPUT_FUZZ),8192)
