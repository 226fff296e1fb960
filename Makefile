# Two commands do all the set-up on a fresh machine: `make demo` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl

.PHONY: demo test test-fast lint typecheck bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/wireclear demo

lint: $(STAMP)
	$(BIN)/ruff check .

typecheck: $(STAMP)
	$(BIN)/mypy

# prints the slowest tests and the suite's wall time at the end (`make test` tells its time)
test: $(STAMP) lint typecheck
	@start=$$(date +%s); $(BIN)/python -m pytest -q --durations=15; rc=$$?; \
	echo "make test: pytest took $$(( $$(date +%s) - start )) s"; exit $$rc

# the inner loop: everything but the tests that run the MuJoCo rig (@pytest.mark.sim)
test-fast: $(STAMP) lint typecheck
	$(BIN)/python -m pytest -q -m "not sim"

bench: $(STAMP)
	$(BIN)/wireclear bench

clean:
	rm -rf $(VENV) runs .pytest_cache .mypy_cache .ruff_cache
