# make validate: libzmp's linear roll model against CommonRoad's multibody
# model (python/zmptools/validate/, docs/validation.md): the lift-time and
# minimum-preview table for the VW Vanagon, about 10 s.
# make paper-validate: the same table, the Fig. 8(a)/(b)-style contours of
# minimum preview over amplitude x frequency for both models and a Fig. 6-style
# trace, into $(PAPER_DIR)/validate (about 1 s per contour cell on one core).
# Neither is part of make check; tests/python/test_validate.py is.
VALIDATE_DIR       ?= $(O)/validate
PAPER_VALIDATE_DIR ?= $(O)/paper/validate
VALIDATE_AMPS      ?= 2:8:7
VALIDATE_FREQS     ?= 0.2:1.6:8
ZMP_VALIDATE = ZMP_LIB=$(abspath $(LIBZMP_SO)) PYTHONPATH=$(CURDIR)/python nice $(PYTHON) -m zmptools.validate

.PHONY: validate paper-validate
validate: $(LIBZMP_SO)
	@mkdir -p $(VALIDATE_DIR)
	$(ZMP_VALIDATE) table -o $(VALIDATE_DIR)/table.txt --csv $(VALIDATE_DIR)/table.csv
	@cat $(VALIDATE_DIR)/table.txt

paper-validate: $(LIBZMP_SO)
	@mkdir -p $(PAPER_VALIDATE_DIR)
	$(ZMP_VALIDATE) table -o $(PAPER_VALIDATE_DIR)/table.txt --csv $(PAPER_VALIDATE_DIR)/table.csv
	$(ZMP_VALIDATE) --bank 8 table -o $(PAPER_VALIDATE_DIR)/table-bank8.txt \
		--csv $(PAPER_VALIDATE_DIR)/table-bank8.csv
	$(ZMP_VALIDATE) contour --amplitudes $(VALIDATE_AMPS) --frequencies $(VALIDATE_FREQS) \
		--out $(PAPER_VALIDATE_DIR)
	$(ZMP_VALIDATE) trace --amplitude 3 --frequency 0.6 --preview 0.18 \
		--out $(PAPER_VALIDATE_DIR)/trace.png
