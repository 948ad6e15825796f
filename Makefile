# The README's two commands: `make demo` and `make test`. Each sets everything up from nothing.
VENV := .venv
BIN := $(VENV)/bin
export PYTHONHASHSEED := 0

.PHONY: setup demo test bench assets clean

setup:
	@bash scripts/setup.sh

assets: setup
	@$(BIN)/gentp assets build

demo: setup assets
	@$(BIN)/gentp quickstart

test: setup assets
	@$(BIN)/python -m pytest -q -x --durations=15 tests

bench: setup assets
	@$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf runs .pytest_cache
