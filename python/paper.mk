# make paper: every figure of the paper's section 4 and build/paper/REPORT.md,
# from the zmp CLI's sweeps (python/zmptools/paper/).  Not part of make check:
# it runs the full grids (3.7 min on two shared cores, 110 s of it the
# brake+steer sweep; REPORT.md lists every run's time).
PAPER_DIR ?= $(O)/paper

# The multibody comparison of issue 6 (python/validate.mk) runs after the
# paper's figures, never beside them: both write under $(PAPER_DIR).
# PAPER_VALIDATE=0 skips it (it takes a few minutes).
PAPER_VALIDATE ?= 1

.PHONY: paper
paper: $(ZMP_CLI) $(LIBZMP_SO)
	PYTHONPATH=$(CURDIR)/python nice $(PYTHON) -m zmptools.paper --zmp $(ZMP_CLI) --out $(PAPER_DIR)
ifeq ($(PAPER_VALIDATE),1)
	@$(MAKE) --no-print-directory paper-validate PAPER_VALIDATE_DIR=$(PAPER_DIR)/validate
endif
