# wl: set-up, tests, benchmark, lint. `make test` works from a fresh clone with nothing else first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install test test-studies bench lint clean reproduce sensitivity profile check-results check-readme check-ray-cluster curves map map-fit map-fine-calibrate map-fine-run map-fine-fit map-runs map-inferred map-inferred-probes headline stage-finished probes probe-q-phase peers runs runs-presets runs-tables opportunism further-runs further-burn ecosystem crowd further ant
# (sensitivity-WORLD stays out of .PHONY: make does not apply pattern rules to phony targets)

install: $(STAMP)

$(STAMP): pyproject.toml setup.py
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --upgrade pip >/dev/null
	$(BIN)/pip install -e '.[test,ray,peers,mo]'
	touch $(STAMP)

# The suite on every core (pytest-xdist; a worker that runs out of tests takes some of the other's).
# First the kernels are compiled once, half in each of two processes (wlcli/_warm.py), so that the two
# workers do not both compile the same ones (with a warm cache it takes seconds). The further-work
# experiments' own tests (the crowd, the ecosystem: marked `study`) run in `make test-studies`, about
# 3 minutes of compiling their kernels from nothing; CI runs both (.ci/run).
test: install
	$(BIN)/python -m wlcli._warm
	$(BIN)/python -m pytest -n auto --dist worksteal -m "not study"

test-studies: install
	$(BIN)/python -m pytest -n auto --dist worksteal -m study

bench: install
	$(BIN)/wl bench

lint: install
	$(BIN)/ruff check wlcli tests
	$(BIN)/ruff format --check wlcli tests

clean:
	rm -rf $(VENV) build *.egg-info

# The paper-scale comparison from nothing, in one world: scores the fixed programs and the
# unsearched learners (q, hierarchical, q-table) on 20 repetitions (the searched methods' picks
# are held out on 20 too), searches every W-method's strengths with the recipes' [search]
# settings (docs/evolve.md), writing into DIR.new and swapping it in only when every run
# finished. $(call comparison,DIR,WORLD)
FIXED := hand-coded hand-coded-plus random
SEARCHED := negotiated wq w-learning collective-happiness collective-unhappiness w-learning-full
TRAINED := q hierarchical q-table agent-hierarchy
define comparison
	rm -rf $(1).new
	for m in $(FIXED); do $(BIN)/wl evaluate --method $$m --seed 1 --repeats 20 --world $(2) --out $(1).new/$$m || exit 1; done
	for m in $(TRAINED); do $(BIN)/wl evaluate --recipe recipes/found/$$m.toml --seed 1 --repeats 20 --world $(2) --out $(1).new/$$m || exit 1; done
	for m in $(SEARCHED); do $(BIN)/wl evolve --recipe recipes/found/$$m.toml --seed 1 --world $(2) --out $(1).new/evolve-$$m || exit 1; done
	rm -rf $(1).old; [ ! -d $(1) ] || mv $(1) $(1).old
	mv $(1).new $(1) && rm -rf $(1).old
endef

# The paper's comparison in the calibrated default world; then the tables and figures.
reproduce: install
	$(call comparison,results/runs,default)
	$(BIN)/wl compare --out results/tables --found recipes/found/strengths --document docs/results.md

# SPEC §9: the same comparison in every other world preset (each calibrated on its own by the
# plain hand-coded program, and spec-1 as it was), then the tables with results/tables/sensitivity.md.
SENSITIVITY_WORLDS := spec-1 open slide
sensitivity: install $(addprefix sensitivity-,$(SENSITIVITY_WORLDS))
	$(BIN)/wl compare --out results/tables --found recipes/found/strengths --document docs/results.md

sensitivity-%: install
	$(call comparison,results/sensitivity/$*,$*)


# Where the time of one paper-scale reproduction goes, by stage (docs/engine.md): the comparison of
# `make reproduce` run into a scratch folder with WL_PROFILE set, then `wl bench --profile`.
PROFILE_DIR ?= /tmp/wl-profile
profile: export WL_PROFILE = $(PROFILE_DIR)/stages.jsonl
profile: install
	rm -rf $(PROFILE_DIR) && mkdir -p $(PROFILE_DIR)
	$(call comparison,$(PROFILE_DIR)/runs,default)
	$(BIN)/wl bench --profile $(PROFILE_DIR)/stages.jsonl

# Speed or refactoring work must not move a result: rerun the default world's comparison into a
# scratch folder and compare its tables with the committed ones, digit for digit.
CHECK_DIR ?= /tmp/wl-check
CHECKED_TABLES := house_robot breakdown winners competition_length
check-results: install
	rm -rf $(CHECK_DIR) && mkdir -p $(CHECK_DIR)
	$(call comparison,$(CHECK_DIR)/runs,default)
	$(BIN)/wl compare --runs $(CHECK_DIR)/runs --out $(CHECK_DIR)/tables --no-figures
	for t in $(CHECKED_TABLES); do diff results/tables/$$t.csv $(CHECK_DIR)/tables/$$t.csv || exit 1; done
	@echo "check-results: the tables match results/tables digit for digit"

# README's commands leave a fresh clone's `git status` clean (issue 34): every `wl ...` line of README's
# "Using it" block, one after another, in a clone at README_DIR (this checkout's .venv, the clone's code
# on PYTHONPATH); each must exit 0, and after each nothing tracked may have changed.
README_DIR ?= /tmp/wl-readme
check-readme: install
	rm -rf $(README_DIR) && git clone -q . $(README_DIR)
	cd $(README_DIR) && awk '/^## Using it/ {f = 1} f && /^```bash/ {b = 1; next} b && /^```/ {exit} b' README.md \
		| sed 's/ *#.*//' | grep '^wl ' > $(README_DIR).commands && test -s $(README_DIR).commands
	cd $(README_DIR) && while read -r cmd; do \
		echo "+ $$cmd"; \
		PYTHONPATH=$(README_DIR) timeout 1800 $(CURDIR)/$(BIN)/$$cmd > $(README_DIR).log 2>&1 < /dev/null \
			|| { tail -5 $(README_DIR).log; exit 1; }; \
		test -z "$$(git status --porcelain)" || { git status --porcelain; exit 1; }; \
	done < $(README_DIR).commands
	@echo "check-readme: every command of README's Using it block ran, and git status stayed clean"

# The runs on a real two-node Ray cluster started on this machine (a head and a second node, each
# with its own CPU) give the records of local runs (issue 37; tests/test_ray_cluster.py, about a minute).
check-ray-cluster: install
	WL_RAY_CLUSTER=1 $(BIN)/python -m pytest tests/test_ray_cluster.py -p no:cacheprovider

# Learning curves of the nets (issue 21): held-out score against experience, CURVE_SEEDS learning
# seeds each, 20 repetitions a point; results/curves/*.csv and results/figures/learning_curves.png.
CURVE_SEEDS ?= 1-5
curves: install
	rm -rf results/curves.new
	$(BIN)/wl curve --recipe recipes/found/q.toml --seeds $(CURVE_SEEDS) --every 10 --out results/curves.new
	$(BIN)/wl curve --recipe recipes/found/hierarchical.toml --seeds $(CURVE_SEEDS) --every 10 --out results/curves.new
	$(BIN)/wl curve --recipe recipes/found/w-learning-full.toml --strengths-from results/runs/evolve-w-learning-full \
		--seeds $(CURVE_SEEDS) --every 2 --out results/curves.new --figure results/figures/learning_curves.png
	rm -rf results/curves && mv results/curves.new results/curves

# The map of worlds (issue 22, SPEC §9.1): every cell of recipes/map/grid.toml calibrated by the plain
# program, every method run in the cells that land (resumable job by job), then results/tables/map.*
# and results/figures/map.png. EXECUTOR=ray spreads the jobs over a Ray cluster (RAY_ADDRESS).
EXECUTOR ?= local
map: install
	$(BIN)/wl map --grid recipes/map/grid.toml --out results/map --executor $(EXECUTOR)

# The fit of the map to the paper's table (issue 37, docs/map.md "The fit to the paper's table"):
# results/tables/map_fit.{md,csv} and map_loo.{md,csv} from the map's records and, where a cell has
# them, its independent runs under FIT_RUNS (`make map-runs`), and those runs' across-runs and claims
# tables per cell (FIT_TABLES/map-runs, figure FIT_FIGURES/map-runs/runs_claims_map.png). Tables only:
# nothing is run.
FIT_GRID ?= recipes/map/grid.toml
FIT_OUT ?= results/map
FIT_RUNS ?= results/map-runs
FIT_TABLES ?= results/tables
FIT_FIGURES ?= results/figures
map-fit: install
	$(BIN)/wl map --grid $(FIT_GRID) --out $(FIT_OUT) --steps tables --tables $(FIT_TABLES) \
		--figures $(FIT_FIGURES) $(if $(wildcard $(FIT_RUNS)),--cell-runs $(FIT_RUNS))
	$(if $(wildcard $(FIT_RUNS)),$(BIN)/wl runs --out $(FIT_RUNS) --steps tables --tables $(FIT_TABLES)/map-runs \
		--figures $(FIT_FIGURES)/map-runs)

# The finer grid near the fit (issue 37, docs/map.md): recipes/map/fine.toml's 40 cells calibrated by
# the plain program alone, into results/map-fine, resumable cell by cell (a calibrated cell is read,
# not measured again; a cell cut short is measured again from its start). Calibration only.
map-fine-calibrate: install
	$(BIN)/wl map --grid recipes/map/fine.toml --out results/map-fine --steps calibrate

# One run of every method of the finer grid in each of its landed cells (resumable job by job), its
# map tables in results/tables/map-fine and figures/map-fine, and its fit (map_fit, map_loo) there.
map-fine-run: install
	$(BIN)/wl map --grid recipes/map/fine.toml --out results/map-fine --steps run,tables --executor $(EXECUTOR) \
		--tables results/tables/map-fine --figures results/figures/map-fine
	$(MAKE) map-fine-fit

# The finer grid's fit (as map-fit's, with its independent runs from `make map-runs`). Tables only.
map-fine-fit: install
	$(MAKE) map-fit FIT_GRID=recipes/map/fine.toml FIT_OUT=results/map-fine FIT_RUNS=results/map-fine-runs \
		FIT_TABLES=results/tables/map-fine FIT_FIGURES=results/figures/map-fine

# The map across learnings (issue 37): MAP_RUNS_N independent runs (run k at seed k; run 1 is the map's
# own job again) of every method the map runs, in every landed cell of the map with internal walls
# (results/map-runs/CELL/run-KK/METHOD) and in the finer grid's cells the fit rule names (FINE_CELLS:
# those whose distance lies inside the nearest cell's interval in results/tables/map-fine/map_fit.csv,
# so after `make map-fine-run`; results/map-fine-runs), one `wl runs` per cell, resumable job by job.
# Runs only: `make map-fit` (and the map-fine one) read them into the fit tables.
MAP_RUNS_N ?= 3
MAP_METHODS = $(shell $(BIN)/python -c "from wlcli.experiment.worldmap import load_grid; \
	print(','.join(load_grid('recipes/map/grid.toml').methods))")
# Every landed cell with internal walls, nearest to the paper's table first (results/tables/map_fit.csv's
# rank: the order only decides which cells finish first when a session ends, not what any run does).
MAP_WALLED = $(shell $(BIN)/python -c "import pandas as pd, os; t = pd.read_csv('results/tables/map_fit.csv').sort_values('rank'); \
	print(' '.join(f'results/map/cells/{c}/world.toml' for c, w in zip(t.cell, t.internal_walls) \
	if w > 0 and os.path.isfile(f'results/map/cells/{c}/world.toml')))")
FINE_CELLS ?= $(shell $(BIN)/python -c "import pandas as pd; t = pd.read_csv('results/tables/map-fine/map_fit.csv'); \
	print(' '.join(t.cell[t.within_best.astype(bool)]))" 2>/dev/null)
map-runs: install
	for w in $(MAP_WALLED); do \
		$(BIN)/wl runs --world $$w --n $(MAP_RUNS_N) --methods $(MAP_METHODS) --out results/map-runs \
			--steps run --executor $(EXECUTOR) || exit 1; \
	done
	for c in $(FINE_CELLS); do \
		$(BIN)/wl runs --world results/map-fine/cells/$$c/world.toml --n $(MAP_RUNS_N) --methods $(MAP_METHODS) \
			--out results/map-fine-runs --steps run --executor $(EXECUTOR) || exit 1; \
	done

# The inferred world (issue 37, docs/map.md "The inferred world"): the cell nearest to the paper's table by
# the fit rule among those with MAP_RUNS_N runs of every mapped method (the map's walled cells and the finer
# grid's 'within' cells, from their fit tables, which it first makes again from every run landed: map-fit, map-fine-fit),
# and the runner-up where its distance lies inside the winner's interval (wlcli/results/fit.py `inferred`,
# committed before any run there). INFER_N runs of every method in each (w-learning-full's search at 60 x 30
# included), resumable job by job, into results/inferred; then its across-runs and claims tables in
# results/tables/inferred. Chosen by learned scores: labelled so, and nothing is tuned or calibrated there.
INFER_N ?= 10
INFERRED = $(shell $(BIN)/python -c "from wlcli.results.maptables import inferred_worlds; \
	print(' '.join(map(str, inferred_worlds({'results/map': 'results/tables/map_fit.csv', \
	'results/map-fine': 'results/tables/map-fine/map_fit.csv'}))))")
map-inferred: install map-fit map-fine-fit
	@[ -n "$(INFERRED)" ] || { echo "make map-inferred: no cell has $(MAP_RUNS_N) runs in a fit table yet (make map-runs, make map-fit)"; exit 2; }
	for w in $(INFERRED); do \
		$(BIN)/wl runs --world $$w --n $(INFER_N) --out results/inferred --steps run --executor $(EXECUTOR) || exit 1; \
	done
	$(MAKE) headline

# README's headline (issue 37): the paper's table beside ours in the default world (results/tables, `make runs`)
# and in the inferred world and its runner-up (their tables made again from the runs landed in
# results/inferred), each across its runs, and each claim's verdict in each: results/tables/headline.{md,csv},
# headline_claims.csv, and docs/results.md made again with it. Tables only: nothing is run.
INFERRED_CELLS = $(foreach w,$(INFERRED),$(notdir $(patsubst %/,%,$(dir $(w)))))
headline: install
	@[ -n "$(INFERRED)" ] || { echo "make headline: no inferred world yet (make map-runs, make map-fit)"; exit 2; }
	$(BIN)/wl runs --out results/inferred --steps tables --tables results/tables/inferred --figures results/figures/inferred
	$(BIN)/python -c "from wlcli.results.headline import write; import sys; c = sys.argv[1:]; \
		labels = ['inferred'] + [f'runner-up {k}' if k > 1 else 'runner-up' for k in range(1, len(c))]; \
		worlds = {'default': ('results/tables', 'default'), **{l: ('results/tables/inferred', w) for l, w in zip(labels, c)}}; \
		titles = {'default': 'default world', **{l: f'{l} ({w})' for l, w in zip(labels, c)}}; \
		print(*write(worlds, titles, 'results/tables'), sep=', ')" $(INFERRED_CELLS)
	$(BIN)/python -c "from pathlib import Path; from wlcli.results.document import results_document; \
		from wlcli.results.store import write_text_atomic; \
		write_text_atomic(Path('docs/results.md'), results_document(Path('results/tables'))); print('docs/results.md')"

# Hierarchical's probes in the inferred world (issue 37, docs/map.md): its agents' greedy moves (`wl probe
# agents`) and its switch four ways over the same agents (`wl probe switch`, seeds 1-5, 20 repetitions), as
# docs/neural.md ran them in the default world: do the agents bound the method below the plain program there
# too? Resumable probe by probe, into results/inferred-probes/CELL; then results/tables/inferred/probe_switch.
# {md,csv} beside the default world's (results/probes/switch), each with its plain program over its runs.
map-inferred-probes: install
	@[ -n "$(INFERRED)" ] || { echo "make map-inferred-probes: no inferred world yet (make map-runs, make map-fit)"; exit 2; }
	for w in $(INFERRED); do c=$$(basename $$(dirname $$w)); d=results/inferred-probes/$$c; \
		[ -f $$d/agents.json ] || $(BIN)/wl probe agents --recipe hierarchical --seed 1 --world $$w --out $$d || exit 1; \
		for k in 1 2 3 4 5; do [ -f $$d/switch/seed-$$k/switch.json ] || $(BIN)/wl probe switch --seed $$k \
			--world $$w --set evaluate.repeats=20 --out $$d/switch/seed-$$k || exit 1; done; \
	done
	$(BIN)/python -c "from wlcli.results.probetables import write; import sys; w = sys.argv[1:]; \
		print(*write({'default': 'results/probes/switch', **{c: f'results/inferred-probes/{c}/switch' for c in w}}, \
		{'default': 'results/independent/default', **{c: f'results/inferred/{c}' for c in w}}, 'results/tables/inferred'), sep=', ')" \
		$(INFERRED_CELLS)

# Issue 37's long runs, while they go on: stage for git every finished job's folder (one with its
# result.json) under the map's, the finer grid's and the inferred world's run folders, so a session can
# commit what has landed and leave the jobs in flight (their checkpoints stay out of git: .gitignore),
# and the inferred world's probe records (results/inferred-probes).
RUN_FOLDERS = results/map-fine/cells results/map-runs results/map-fine-runs results/inferred
stage-finished:
	@n=0; for r in $$(find $(wildcard $(RUN_FOLDERS)) -name result.json 2>/dev/null | sort); do \
		git add "$$(dirname "$$r")"; n=$$((n + 1)); done; echo "stage-finished: $$n finished jobs staged"
	@n=0; for r in $$([ -d results/inferred-probes ] && find results/inferred-probes \( -name switch.json -o -name agents.json \) | sort); do \
		git add "$$r"; n=$$((n + 1)); done; echo "stage-finished: $$n probe records staged"

# The probes of the nets (issue 21, docs/neural.md): the procedure's variants as learning curves of
# q and hierarchical, from their recipes as they stood before the replay was tuned
# (recipes/probes/*-issue13.toml), the agents' greedy moves, the switch four ways, the nets' capacity,
# and what the Q phase's settings do to the agents and to the methods built on them (`probe-q-phase` alone).
PROBE_DIR := results/probes
probes: install
	for v in "paper:" "sweeps-5:--set learn.sweeps=5" "sweeps-1:--set learn.sweeps=1" "frozen:--set learn.frozen_targets=true" \
		"memory-10:--set learn.memory_trials=10" "memory-10-frozen:--set learn.memory_trials=10 --set learn.frozen_targets=true"; do \
		name=$${v%%:*}; sets=$${v#*:}; \
		for m in hierarchical q; do \
			$(BIN)/wl curve --recipe recipes/probes/$$m-issue13.toml --seeds 1-5 --every 10 \
				--out $(PROBE_DIR)/procedure/$$name $$sets || exit 1; \
		done; \
	done
	$(BIN)/wl probe agents --recipe hierarchical --seed 1 --out $(PROBE_DIR)
	for k in 1 2 3 4 5; do $(BIN)/wl probe switch --seed $$k --set evaluate.repeats=20 --out $(PROBE_DIR)/switch/seed-$$k || exit 1; done
	for h in 10 20 80; do $(BIN)/wl probe capacity --seed 1 --set learn.hidden=$$h --set evaluate.repeats=20 \
		--out $(PROBE_DIR)/capacity-hidden$$h || exit 1; done
	$(MAKE) probe-q-phase
	$(BIN)/python studies/probes/probe_table.py

probe-q-phase: install
	$(BIN)/wl probe q-phase --seeds 1-10 --set evaluate.repeats=20 --out $(PROBE_DIR)/q-phase

# The peer row (issue 21, docs/neural.md): Stable-Baselines3's DQN at its defaults, trained on
# wl/HouseRobot-v0 with q's experience (140,000 interactions) and gamma 0.6, scored on the houses
# of runs PEER_SEEDS (seed k = run k of results/independent); results/peers, results/tables/peers.md.
PEER_SEEDS ?= 1-3
peers: install
	$(BIN)/wl peer --algo dqn --seeds $(PEER_SEEDS) --world default --out results/peers
	$(BIN)/python studies/peers/peer_table.py

# Opportunism (issue 24, docs/further.md): how often each method's action also serves an agent other
# than the one it obeyed, judged by one reference set of agents, seeds 1-3, in the default world.
OPPORTUNISM_METHODS := random hand-coded hand-coded-plus q hierarchical q-table agent-hierarchy wq negotiated \
	w-learning collective-happiness collective-unhappiness w-learning-full
opportunism: install
	for k in 1 2 3; do for m in $(OPPORTUNISM_METHODS); do \
		$(BIN)/wl probe opportunism --method $$m --seed $$k --out results/probes/opportunism/seed-$$k || exit 1; \
	done; done
	$(BIN)/python studies/further/opportunism_table.py

# Experiment 1 of issue 24 (docs/further.md): the opportunity world calibrated by the plain program
# (recipes/further/opportunity.toml, as a one-cell map), then 5 independent runs of hand-coded, W=Q,
# W-learning and negotiated W-learning in it; results/tables/further_opportunity.md beside the default's.
FURTHER_CELL := results/further/opportunity/cells/noise0.30-noslide-walls3/world.toml
further-runs: install
	$(BIN)/wl map --grid recipes/further/opportunity.toml --out results/further/opportunity --steps calibrate
	$(BIN)/wl runs --world $(FURTHER_CELL) --n 5 --methods hand-coded,wq,w-learning,negotiated \
		--out results/further/runs --steps run --executor $(EXECUTOR)
	$(BIN)/python studies/further/further_table.py
	$(BIN)/python studies/further/further_opportunism.py

# Experiment 2 of issue 24 (docs/further.md): the burn-down world (a fire left large for 20 steps
# burns the house down) calibrated by the plain program, then 5 independent runs of hand-coded, W=Q,
# W-learning, negotiated and both collective methods; results/tables/further_burn.md. A search's
# learning runs on one core, so the jobs run side by side as Ray tasks, one core each (6.5 min on
# 2 cores; BURN_EXECUTOR=local runs them one after another, 10.4 min).
BURN_EXECUTOR ?= ray
BURN_CELL := results/further/burn/cells/noise0.30-noslide-walls3/world.toml
further-burn: install
	$(BIN)/wl map --grid recipes/further/burn.toml --out results/further/burn --steps calibrate
	$(BIN)/wl runs --world $(BURN_CELL) --n 5 \
		--methods hand-coded,wq,w-learning,negotiated,collective-happiness,collective-unhappiness \
		--out results/further/burn-runs --steps run --executor $(BURN_EXECUTOR)
	$(BIN)/python studies/further/further_burn.py

# Experiment 4 of issue 24 (docs/further.md): agents arriving and leaving, nothing re-learnt, for
# W=Q and negotiated W-learning from runs 1-5 of the default world; results/tables/further_ecosystem.md.
ecosystem: install
	$(BIN)/python studies/further/further_ecosystem.py

# Experiment 3 of issue 24 (docs/further.md): crowds of 8, 16, 32 agents after putting out fire,
# arbitrated by W-learning and negotiated W-learning, against one Q-learner; results/tables/further_crowd.md.
crowd: install
	$(BIN)/python studies/further/further_crowd.py

# Ant World (issue 25, docs/antworld.md): every method of wlcli.problems on it, 5 learnings each
# (results/tables/ant_world.{md,csv}), then the arbiters' strengths searched at the same seeds by the house's
# search at 60 x 30 (results/tables/ant_world_searched.{md,csv}); 2 min 59 s in all on 2 cores (docs/antworld.md).
ant: install
	$(BIN)/python studies/antworld/ant_table.py
	$(BIN)/python studies/antworld/ant_search.py

# Every experiment of issue 24.
further: further-runs further-burn crowd ecosystem

# Independent runs (issue 23, docs/claims.md): N whole pipelines of every method in WORLD, run k at
# seed k (run 1 is the single-run table of `make reproduce`), resumable job by job, into
# results/independent/WORLD/run-KK/METHOD; then the across-runs tables (results/tables/across_runs.*,
# claims.*) and figures over every world there. EXECUTOR=ray spreads the jobs over a Ray cluster.
N ?= 10
WORLD ?= default
RUNS_DIR := results/independent
runs: install
	$(BIN)/wl runs --world $(WORLD) --n $(N) --out $(RUNS_DIR) --executor $(EXECUTOR)

# Every preset: N_DEFAULT runs in the default world, N_OTHER in each other preset, then the tables.
N_DEFAULT ?= 10
N_OTHER ?= 5
runs-presets: install
	$(BIN)/wl runs --world default --n $(N_DEFAULT) --out $(RUNS_DIR) --executor $(EXECUTOR) --steps run
	for w in $(SENSITIVITY_WORLDS); do $(BIN)/wl runs --world $$w --n $(N_OTHER) --out $(RUNS_DIR) --executor $(EXECUTOR) --steps run || exit 1; done
	$(BIN)/wl runs --out $(RUNS_DIR) --steps tables

runs-tables: install
	$(BIN)/wl runs --out $(RUNS_DIR) --steps tables
