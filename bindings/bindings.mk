# Shipped bindings (docs/binding.md): each bindings/NAME.bind.ini is written by
# zmp-bind from bindings/NAME.args.  Committed; check-bindings fails when one
# differs from a fresh generation.
#
#   make bindings         regenerate them
#   make check-bindings   (part of make check)

BINDINGS := $(patsubst bindings/%.args,bindings/%.bind.ini,$(wildcard bindings/*.args))
BIND_CMD = PYTHONDONTWRITEBYTECODE=1 PYTHONPATH=$(CURDIR)/python $(PYTHON) -m zmptools.bind

CHECK_TARGETS += check-bindings

.PHONY: bindings check-bindings
bindings:
	@set -e; for a in $(wildcard bindings/*.args); do \
	    echo "zmp-bind @$$a"; $(BIND_CMD) @$$a -o $${a%.args}.bind.ini; done

check-bindings:
	@mkdir -p $(O)/bindings
	@set -e; for a in $(wildcard bindings/*.args); do \
	    n=$$(basename $${a%.args}); \
	    $(BIND_CMD) @$$a -o $(O)/bindings/$$n.bind.ini; \
	    diff -u bindings/$$n.bind.ini $(O)/bindings/$$n.bind.ini || \
	        { echo "check-bindings: bindings/$$n.bind.ini is not what zmp-bind writes from $$a (make bindings)"; exit 1; }; \
	done; echo "check-bindings: $(words $(wildcard bindings/*.args)) bindings match zmp-bind"
