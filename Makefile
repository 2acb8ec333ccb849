# wl: set-up, tests, benchmark, lint. `make test` works from a fresh clone with nothing else first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install test bench lint clean reproduce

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

# The paper-scale comparison from nothing: scores the fixed programs and the unsearched learners
# (q, hierarchical, q-table), searches every W-method's strengths (--share-q, docs/evolve.md),
# then rebuilds results/tables and results/figures. Writes into results/runs.new and swaps it
# in only when every run finished.
# The search settings are the recipes' [search] sections: 60 x 30 with --share-q, and a
# population of 30 for w-learning-full (the paper: "population <= 60"), whose 30,000-step
# replay makes a generation of 60 take 19 s here.
SEARCHED := negotiated wq w-learning collective-happiness collective-unhappiness w-learning-full
TRAINED := q hierarchical q-table
reproduce: install
	rm -rf results/runs.new
	$(BIN)/wl evaluate --method hand-coded --seed 1 --out results/runs.new/hand-coded
	$(BIN)/wl evaluate --method random --seed 1 --out results/runs.new/random
	for m in $(TRAINED); do $(BIN)/wl evaluate --recipe recipes/paper/$$m.toml --seed 1 --out results/runs.new/$$m || exit 1; done
	for m in $(SEARCHED); do $(BIN)/wl evolve --recipe recipes/paper/$$m.toml --seed 1 --out results/runs.new/evolve-$$m || exit 1; done
	rm -rf results/runs.old; [ ! -d results/runs ] || mv results/runs results/runs.old
	mv results/runs.new results/runs && rm -rf results/runs.old
	$(BIN)/wl compare --runs results/runs --out results/tables
