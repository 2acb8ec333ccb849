# wl: set-up, tests, benchmark, lint. `make test` works from a fresh clone with nothing else first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install test bench lint clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --upgrade pip >/dev/null
	$(BIN)/pip install -e '.[test,ray]'
	touch $(STAMP)

test: install
	$(BIN)/python -m pytest

bench: install
	$(BIN)/wl bench

lint: install
	$(BIN)/ruff check wlcli tests
	$(BIN)/ruff format --check wlcli tests

clean:
	rm -rf $(VENV) build *.egg-info
