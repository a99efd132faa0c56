# seatopt: every target creates and uses the local virtual environment .venv.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp

.PHONY: install test test-all lint typecheck table11 replay sweep bench refresh-reference clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check --upgrade pip
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)  ## set up .venv with pinned dependencies

lint: $(STAMP)  ## ruff, and the import contract of docs/architecture.md (pyproject.toml)
	$(VENV)/bin/ruff check seatopt tests benchmarks
	$(VENV)/bin/lint-imports --no-cache

typecheck: $(STAMP)  ## mypy over seatopt/ and benchmarks/ ([tool.mypy] in pyproject.toml)
	$(VENV)/bin/mypy

# `make test`: mypy runs beside pytest (its output printed after pytest's); either failing
# fails the target. pytest runs on two cores (pytest-xdist, tests/README.md).
test: lint  ## lint, then types and the fast default test suite on two cores (slow tests excluded)
	@$(VENV)/bin/mypy > $(VENV)/mypy.log 2>&1 & types=$$!; \
	$(PY) -m pytest -q -n 2 --dist loadgroup; tests=$$?; \
	wait $$types; typed=$$?; cat $(VENV)/mypy.log; \
	if [ $$typed -ne 0 ]; then echo "make test: mypy failed (above)"; exit 1; fi; exit $$tests

test-all: lint typecheck  ## every test, including the slow ones
	$(PY) -m pytest -q -m ""

table11: $(STAMP)  ## reproduce the study's Table 11 into runs/table11/
	$(VENV)/bin/seatopt table11

replay: $(STAMP)  ## the paper's optima under every reading, ranked -> runs/replay/
	$(VENV)/bin/seatopt replay

sweep: $(STAMP)  ## the shipped w1/w2 sweep, both models -> runs/sweeps/w1w2/ (SWEEP_ARGS="--set ...")
	$(VENV)/bin/seatopt sweep configs/sweeps/w1w2.yaml $(SWEEP_ARGS)

bench: $(STAMP)  ## print evaluation-speed figures (see BENCHMARKS.md)
	$(VENV)/bin/seatopt bench

refresh-reference: $(STAMP)  ## regenerate runs/reference/ deliberately (see README)
	rm -rf runs/reference
	$(VENV)/bin/seatopt table11 --out runs/reference --runs-root runs/reference/runs --fresh

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .mypy_cache
