# The two set-up commands of the README live here: `make run` and `make test`.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
# Debian packages the test suite needs (SDCC and uCsim for the firmware, Chromium for the page).
DEB_PACKAGES := sdcc sdcc-ucsim chromium

.PHONY: run test test-fast check venv deb-deps firmware bench clean fast-lockstep

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(VENV)/.installed: $(BIN)/python pyproject.toml
	$(BIN)/pip install -q -e '.[test]'
	touch $@

venv: $(VENV)/.installed

# Installs the Debian packages when run as root and any is missing; elsewhere says what is missing.
deb-deps:
	@missing=""; for p in $(DEB_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing Debian packages:$$missing"; \
	    apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q $$missing; \
	  else echo "warning: missing Debian packages:$$missing (run as root or apt-get install them)"; fi; \
	fi

# The service on the built-in emulator in real time, the seed course's mission queued and
# started: watch it at http://127.0.0.1:8080/api/v1/robot; Ctrl-C stops it cleanly.
run: venv
	$(BIN)/aksen-bridge serve --emulator --course seed --start A

check: venv
	$(BIN)/ruff check aksen_bridge tests bench
	$(BIN)/ruff format --check aksen_bridge tests bench
	$(BIN)/mypy

# Every test once (tests/run_all.py): the uCsim tests alone, then two phases at the same time:
# the tests marked parallel_safe (pure logic, lockstep, virtual time: most of the CPU) on one
# worker per core at idle priority, and beside them the rest, whose verdicts wait on the wall
# clock (real-time ptys, servers, the browser), one at a time at normal priority.
TEST_WORKERS ?= auto
test: deb-deps venv
	$(MAKE) check
	@$(BIN)/python tests/run_all.py --workers $(TEST_WORKERS)

# The edit-test loop: everything but the tests marked slow (real-time deliveries, sweeps, the
# million-frame campaigns); about a minute (74 s on 2026-12-17's slower 2-core machine). CI runs
# `make test`, which runs them all.
test-fast: venv
	$(BIN)/python -m pytest -q -m "not slow"

# Optional: the lockstep's hot modules compiled with mypyc into build/fast-lockstep/ (about two
# minutes); every process of this checkout then runs them while every source is as built, else
# pure Python (AKSEN_BRIDGE_COMPILED=0: pure Python always).
fast-lockstep: venv
	$(BIN)/python -c 'from aksen_bridge._compiled import build; build()'

firmware:
	$(MAKE) -C firmware_stub

bench: venv
	$(BIN)/aksen-bridge bench --out bench/results.json

clean:
	rm -rf $(VENV) build firmware_stub/build .pytest_cache .mypy_cache .ruff_cache
