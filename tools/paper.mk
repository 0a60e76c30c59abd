# make paper: every figure of the paper's section 4 and build/paper/REPORT.md,
# from the zmp CLI's sweeps (tools/zmptools/paper.py).  Not part of make check:
# it runs the full grids (about 10 s on two cores).
PAPER_DIR ?= $(O)/paper

.PHONY: paper
paper: $(ZMP_CLI)
	PYTHONPATH=$(CURDIR)/tools nice $(PYTHON) -m zmptools.paper --zmp $(ZMP_CLI) --out $(PAPER_DIR)
