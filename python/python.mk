# The Python tools (python/zmptools), the end-to-end tests over a real vcan,
# the latency bench and the demo.
#
#   make check-python   unit tests of the tools, no CAN bus (tests/python)
#   make check-lint     ruff over the Python sources, mypy --strict over zmptools
#   make check-e2e      zmpd on a real vcan (tests/e2e), through tools/vcan-run
#   make bench-latency  IMU -> ZMP_STATUS latency, zmpd against a bare C echo
#   make demo           deps, build, vcan, zmpd + closed-loop plant, fig6.png
#
# The tools load the plain build of the library (ZMP_LIB): with SANITIZE=1
# zmpd and the C tests are the sanitized ones, while Python loading an ASan
# library would need the runtime preloaded into the interpreter (matplotlib
# does not survive that).

# $(VCAN_RUN), the bus tests' runner: tools/vm/vm.mk.
ZMP_ECHO    := $(O)/bin/zmp-echo
E2E_DIR     := $(O)/e2e
DEMO_DIR    := $(O)/demo
E2E_TIMEOUT ?= 1500
# The VM boots in 8 s on a quiet machine and past 60 s on one shared by
# several VMs: wait longer than vcan-run's default before calling it down.
E2E_BOOT_TIMEOUT ?= 240
PY_LIB      := build/lib/libzmp.so

PY_ENV := PYTHONDONTWRITEBYTECODE=1 PYTHONPATH=$(CURDIR)/python ZMP_LIB=$(CURDIR)/$(PY_LIB)

ifneq ($(PY_LIB),$(LIBZMP_SO))
.PHONY: $(PY_LIB)
$(PY_LIB):
	$(MAKE) --no-print-directory SANITIZE=0 O=build $(PY_LIB)
endif

BUILD_TARGETS += $(ZMP_ECHO)
CHECK_TARGETS += check-python check-lint check-e2e
BENCH_TARGETS += bench-latency

$(ZMP_ECHO): $(O)/obj/tools/echo/echo.o
	@mkdir -p $(@D)
	$(CC) $(ALL_LDFLAGS) -o $@ $^

.PHONY: check-python check-lint check-e2e bench-latency demo

# The Python sources through ruff, then the package through mypy --strict
# (python/pyproject.toml says which rules; every module is strict).
check-lint:
	@echo "== ruff"
	@$(CURDIR)/.venv/bin/ruff check --config python/pyproject.toml --output-format concise \
	    python dbc bindings
	@echo "== mypy"
	@cd python && $(CURDIR)/.venv/bin/mypy --config-file pyproject.toml \
	    --cache-dir $(CURDIR)/$(O)/mypy zmptools

# pytest's exit status 5 (nothing collected) is a failure like any other.
check-python: $(PY_LIB) $(ZMP_CLI) $(ZMPD)
	@$(PY_ENV) ZMP_CLI=$(abspath $(ZMP_CLI)) ZMP_ZMPD=$(abspath $(ZMPD)) $(PYTHON) -m pytest -q -p no:cacheprovider tests/python; rc=$$?; \
	[ $$rc -eq 5 ] && echo "check-python: no tests collected" >&2; exit $$rc

# ZMP_E2E_REQUIRE turns "no vcan" from a skip into a failure: make check must
# not pass without having run them.
check-e2e: $(ZMPD) $(ZMP_CLI) $(PY_LIB) $(ZMP_ECHO)
	@mkdir -p $(E2E_DIR); rm -f $(E2E_DIR)/e2e-metrics.jsonl; \
	t0=$$(date +%s.%N); \
	$(PY_ENV) ZMP_E2E_REQUIRE=1 ZMP_ZMPD=$(abspath $(ZMPD)) ZMP_CLI=$(abspath $(ZMP_CLI)) \
	  ZMP_SANITIZE=$(if $(filter 1,$(SANITIZE)),1,0) \
	  $(VCAN_RUN) --timeout $(E2E_TIMEOUT) --boot-timeout $(E2E_BOOT_TIMEOUT) --results $(E2E_DIR) -- \
	  $(PYTHON) -m pytest -q -p no:cacheprovider -rs --durations=12 tests/e2e; rc=$$?; \
	t1=$$(date +%s.%N); \
	[ $$rc -eq 5 ] && echo "check-e2e: no tests collected" >&2; \
	awk -v a=$$t0 -v b=$$t1 'BEGIN { printf "check-e2e: %.1f s (VM boot included)\n", b - a }'; \
	[ -f $(E2E_DIR)/e2e-metrics.jsonl ] && sed 's/^/check-e2e: /' $(E2E_DIR)/e2e-metrics.jsonl; \
	exit $$rc

# The per-script table of docs/scenarios.md: every shipped script in closed
# loop with zmpd over vcan (tests/e2e/test_scripts.py; check-e2e runs three
# of them), its records turned into the markdown table.
SCEN_DIR := $(O)/scenarios
.PHONY: scenarios-table
scenarios-table: $(ZMPD) $(ZMP_CLI) $(PY_LIB)
	@mkdir -p $(SCEN_DIR); rm -f $(SCEN_DIR)/e2e-metrics.jsonl
	$(PY_ENV) ZMP_E2E_REQUIRE=1 ZMP_E2E_ALL_SCRIPTS=1 ZMP_ZMPD=$(abspath $(ZMPD)) \
	  ZMP_CLI=$(abspath $(ZMP_CLI)) $(VCAN_RUN) --timeout $(E2E_TIMEOUT) --boot-timeout $(E2E_BOOT_TIMEOUT) --results $(SCEN_DIR) -- \
	  $(PYTHON) -m pytest -q -p no:cacheprovider tests/e2e/test_scripts.py
	$(PY_ENV) $(PYTHON) -m zmptools.scripttable $(SCEN_DIR)/e2e-metrics.jsonl | tee $(SCEN_DIR)/table.md

# The minimum preview of every shipped script, at its speed profile and at its
# first speed held (zmp sim --input --format min-preview; docs/scenarios.md).
.PHONY: scenarios-preview
scenarios-preview: $(ZMP_CLI) $(PY_LIB)
	@mkdir -p $(SCEN_DIR)
	$(PY_ENV) $(PYTHON) -m zmptools.scripttable previews $(ZMP_CLI) vehicles/gmc2500-1989.ini \
	  scenarios/*.toml | tee $(SCEN_DIR)/previews.md

bench-latency: $(ZMPD) $(PY_LIB) $(ZMP_ECHO)
	@mkdir -p $(O)/bench
	$(PY_ENV) $(VCAN_RUN) --timeout 900 --results $(O)/bench -- \
	  $(PYTHON) -m zmptools.latency --zmpd $(abspath $(ZMPD)) --echo $(abspath $(ZMP_ECHO))

# One command on a fresh machine.  deps first, on its own: the build needs
# what it installs (cantools generates zmpd's DBC code).  The plot is drawn
# on the host after the VM is gone (matplotlib is slow under emulation).
demo:
	bash tools/deps.sh
	$(MAKE) --no-print-directory $(ZMPD) $(PY_LIB)
	@mkdir -p $(DEMO_DIR)
	$(PY_ENV) $(VCAN_RUN) --timeout 600 --results $(DEMO_DIR) -- \
	  $(PYTHON) -m zmptools.demo --zmpd $(abspath $(ZMPD)) --out $(abspath $(DEMO_DIR))
	$(PY_ENV) MPLBACKEND=Agg $(PYTHON) -m zmptools.plot $(DEMO_DIR)/with.csv $(DEMO_DIR)/without.csv \
	  --labels "with zmpd's correction,corrections ignored" -o $(DEMO_DIR)/fig6.png \
	  --title "zmpd over SocketCAN: -8.5 deg at 0.55 Hz, 26.8 m/s, 8 deg bank, T = 0.4 s"
	@echo "demo: wrote $(DEMO_DIR)/fig6.png"
