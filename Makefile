# mocap → humanoid pipeline. `make help` lists the targets.
SHELL := /bin/bash
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
PYTHON := $(BIN)/python
ROBOT ?= g1
Q ?=
# BALANCE=1: the dynamics stage also walks with the balance layer, the sweep bisects its rows with it, and step_up,
# stairs and push also run with it, beside the open loop (issue 21)
BALANCE ?=
STAGE = $(PYTHON) -m stages

PIPELINE_SRC := $(sort $(wildcard pipeline/*.py pipeline/*/*.py pipeline/*/*/*.py))
MANIFEST ?= raw/trials.toml
COMPARISON := processed/comparison.csv
REPORT := reports/gait_report.html
DEMO := processed/demo.npz
PLAN := processed/robots/$(ROBOT)/plan.npz
JOINTS_CSV := processed/robots/$(ROBOT)/joints.csv
DMP_JSON := processed/robots/$(ROBOT)/dmp.json
WALK_NPZ := processed/robots/$(ROBOT)/walk_nominal.npz
MOTION_NPZ := processed/robots/$(ROBOT)/motion_nominal.npz
REPLAY_JSON := processed/robots/$(ROBOT)/replay.json
DYNAMICS_JSON := processed/robots/$(ROBOT)/dynamics.json
SWEEP_CSV := processed/robots/$(ROBOT)/sweep.csv
EXPERIMENTS_STAMP := processed/robots/$(ROBOT)/experiments/push.json
CONTROL_SRC := $(sort $(wildcard pipeline/control/*.py pipeline/control/*/*.py))
VALIDATE_SRC := $(sort $(wildcard pipeline/validate/*.py pipeline/validate/*/*.py pipeline/transfer/*.py \
                 pipeline/transfer/*/*.py pipeline/dmp/*.py))
DEMO_CONDITION ?= robot-like
SCALE_RULE ?= height
STRIDES_N ?= 10
MOTION_RATE ?= 50
EVENTS_METHOD ?= auto
# The survey: every capture of SURVEY_DATA retargeted onto each of SURVEY_ROBOTS (stages.survey; about 2-5 min
# per file and robot on 2 cores, so not part of `all`); `make report` then shows its table.
SURVEY_DATA ?= ../shared/data
SURVEY_ROBOTS ?= g1 talos romeo icub
SURVEY_JOBS ?= 2
SURVEY_JSON := processed/survey/survey.json

.PHONY: help setup lock all check survey test bench raw clean ingest events strides compare report filter demo scale ik dmp walk motion replay dynamics sweep experiments FORCE

# A setting's file changes only when its value does, so changing a variable (ROBOT=talos, EVENTS_METHOD=…)
# rebuilds what depends on it, and nothing else.
SETTINGS := processed/.settings
$(SETTINGS)/%.var: FORCE
	@mkdir -p $(SETTINGS); echo '$($*)' | cmp -s - $@ || echo '$($*)' > $@
# a setting's file and a trial's entry are prerequisites of pattern rules only: without this, make would take
# them for intermediate files and delete them after the build, and the next build would redo every trial
.PRECIOUS: $(SETTINGS)/%.var processed/.entries/%.json

help: ## list the targets
	@grep -hE '^[a-z_-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{ printf "  %-8s %s\n", $$1, $$2 }'

$(VENV)/.installed: pyproject.toml constraints.txt
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -c constraints.txt -e '.[dev]'
	touch $@

lock: ## refresh constraints.txt: the newest versions pyproject.toml allows, installed in a fresh venv, frozen
	rm -rf .venv-lock && $(PY) -m venv .venv-lock && .venv-lock/bin/pip install -q -e '.[dev]'
	{ sed -n '1,2p' constraints.txt; .venv-lock/bin/pip freeze --exclude-editable | grep -v mocap2humanoid; } > constraints.tmp
	mv constraints.tmp constraints.txt && rm -rf .venv-lock

setup: $(VENV)/.installed ## create .venv and install the project with its dependencies

all: setup ingest events strides compare filter demo scale ik dmp walk motion replay dynamics report ## build every artifact from raw/ (rebuilds only what is stale), then check the walks
	$(STAGE).check --robot $(ROBOT)

check: $(VENV)/.installed ## one line per check of the robot's walks (replay ZMP, PyBullet); exit 1 if one failed
	$(STAGE).check --robot $(ROBOT)

# replay and dynamics exit 1 when a walk fails its check, after writing their reports: the build goes on to the
# report, and `all` ends with the check lines and a non-zero status. Exit 2 (bad input) stops the build.
TOLERATE_CHECK = || [ $$? -eq 1 ]

# Per-trial targets (issue 19): processed/.trials.mk (stages.trial_rules, remade when the manifest changes)
# holds TRIAL_IDS and one ingest rule per trial, whose prerequisites are the trial's files and its own entry of
# the manifest (processed/.entries/<id>.json, rewritten only when that entry changes); pattern rules make each
# trial's events, strides and joint centres. So `make -j N` runs trials in parallel, and a new or changed trial
# rebuilds its own targets and the aggregates (compare, demo, report) only.
TRIAL_RULES := processed/.trials.mk
INGEST_SRC := $(VENV)/.installed $(PIPELINE_SRC) stages/ingest.py
NO_TRIAL_GOALS := help setup lock test bench raw clean survey check
ifneq ($(filter-out $(NO_TRIAL_GOALS),$(or $(MAKECMDGOALS),all)),)
include $(TRIAL_RULES)
endif
$(TRIAL_RULES): $(MANIFEST) $(SETTINGS)/MANIFEST.var stages/trial_rules.py pipeline/io/make_rules.py pipeline/io/manifest.py | $(VENV)/.installed
	$(STAGE).trial_rules --manifest $(MANIFEST) -o $@ $(Q)
processed/.entries/%.json: | $(TRIAL_RULES) ;

TRIAL_NPZ = $(TRIAL_IDS:%=processed/trials/%.npz)
EVENT_FILES = $(TRIAL_IDS:%=processed/events/%.json)
STRIDE_FILES = $(TRIAL_IDS:%=processed/strides/%.json)
JOINT_FILES = $(TRIAL_IDS:%=processed/joints/%.npz)

ingest: $(TRIAL_NPZ) ## read raw/trials.toml → processed/trials/<trial>.npz + .json (one target per trial)

events: $(EVENT_FILES) ## detect foot strikes / offs → processed/events/<trial>.json (EVENTS_METHOD=auto)

processed/events/%.json: processed/trials/%.npz stages/events.py $(SETTINGS)/EVENTS_METHOD.var
	$(STAGE).events $< --method $(EVENTS_METHOD) -o $@ $(Q)

strides: $(STRIDE_FILES) ## cycles, gait parameters, CoP regions → processed/strides/<trial>.json + .npz

processed/strides/%.json: processed/trials/%.npz processed/events/%.json stages/strides.py
	$(STAGE).strides $< processed/events/$*.json -o $@ $(Q)

compare: $(COMPARISON) ## normal vs robot-like statistics (Tables 5-3, 5-4) → processed/comparison.csv

$(COMPARISON): $(STRIDE_FILES) stages/compare.py pipeline/gait/compare.py pipeline/gait/subjects.py
	$(STAGE).compare $(Q)

report: $(REPORT) ## gait report → reports/gait_report.html + .pdf

# the report reads every file it finds in the robots' folders (every robot built; sweep and experiments too) and the
# survey: each is a prerequisite, so the report never depends on the build's history
REPORT_INPUTS = $(sort $(wildcard processed/robots/*/* processed/robots/*/experiments/*) $(wildcard $(SURVEY_JSON)))
$(REPORT): $(COMPARISON) $(JOINTS_CSV) $(DMP_JSON) $(REPLAY_JSON) $(DYNAMICS_JSON) $(REPORT_INPUTS) $(sort $(wildcard pipeline/report/*.py pipeline/report/*/*.py)) stages/report.py $(SETTINGS)/ROBOT.var
	$(STAGE).report --robot $(ROBOT) $(Q)

filter: $(JOINT_FILES) ## joint centres with constant segment lengths (eqs. 4.11-4.12) → processed/joints/

processed/joints/%.npz: processed/trials/%.npz stages/filter.py
	$(STAGE).filter $< -o $@ $(Q)

demo: $(DEMO) ## the single demonstration (DEMO_CONDITION=robot-like) → processed/demo.npz

$(DEMO): $(EVENT_FILES) stages/demo.py $(SETTINGS)/DEMO_CONDITION.var
	$(STAGE).demo --condition $(DEMO_CONDITION) $(Q)

scale: $(PLAN) ## scaled walking plan + LIPM CoG for ROBOT (default g1) → processed/robots/<robot>/plan.npz

$(PLAN): $(DEMO) stages/scale.py $(wildcard robots/$(ROBOT).toml) $(SETTINGS)/SCALE_RULE.var $(SETTINGS)/STRIDES_N.var
	$(STAGE).scale --robot $(ROBOT) --rule $(SCALE_RULE) --strides $(STRIDES_N) $(Q)

ik: $(JOINTS_CSV) ## whole-body IK (CoG-Jacobian) → processed/robots/<robot>/joints.csv, joints_30hz.csv, feet.npz

$(JOINTS_CSV): $(PLAN) stages/ik.py
	$(STAGE).ik --robot $(ROBOT) $(Q)

dmp: $(DMP_JSON) ## gait DMPs of feet and CoP → processed/robots/<robot>/dmp.json + dmp.npz

$(DMP_JSON): $(JOINTS_CSV) stages/dmp.py $(sort $(wildcard pipeline/dmp/*.py))
	$(STAGE).dmp --robot $(ROBOT) $(Q)

walk: $(WALK_NPZ) ## robot walks generated from the DMPs (nominal, modulated) → walk_<gait>.npz, .json, .csv

$(WALK_NPZ): $(DMP_JSON) stages/walk.py $(VALIDATE_SRC) $(SETTINGS)/STRIDES_N.var
	$(STAGE).walk --robot $(ROBOT) --strides $(STRIDES_N) $(Q)

motion: $(MOTION_NPZ) ## each walk as one motion clip for tracking trainers (fps, root, joints, links; MOTION_RATE Hz) → motion_<gait>.npz

$(MOTION_NPZ): $(WALK_NPZ) stages/motion.py pipeline/transfer/motion.py $(SETTINGS)/MOTION_RATE.var
	$(STAGE).motion --robot $(ROBOT) --rate $(MOTION_RATE) $(Q)

replay: $(REPLAY_JSON) ## kinematic replay of the walks: foot error, slip, limits, multibody ZMP → replay.json, PNG, GIF, mesh renders, 3D viewer (HTML)

$(REPLAY_JSON): $(WALK_NPZ) stages/replay.py $(VALIDATE_SRC)
	$(STAGE).replay --robot $(ROBOT) $(Q) $(TOLERATE_CHECK)

dynamics: $(DYNAMICS_JSON) ## PyBullet check of the nominal walk → dynamics.json, dynamics.npz, dynamics.png, mesh renders

$(DYNAMICS_JSON): $(WALK_NPZ) stages/dynamics.py $(VALIDATE_SRC) $(SETTINGS)/BALANCE.var
	$(STAGE).dynamics --robot $(ROBOT) $(if $(BALANCE),--balance) $(Q) $(TOLERATE_CHECK)

sweep: $(SWEEP_CSV) ## Table 6-1 analogue: largest step length / cadence walked in PyBullet → sweep.csv (minutes; not in all)

$(SWEEP_CSV): $(DMP_JSON) stages/sweep.py $(VALIDATE_SRC) $(SETTINGS)/BALANCE.var
	$(STAGE).sweep --robot $(ROBOT) $(if $(BALANCE),--balance) $(Q)

experiments: $(EXPERIMENTS_STAMP) ## thesis ch. 7 experiments with the online controller in PyBullet → experiments/<name>.json, .png, mesh renders (minutes; not in all)

$(EXPERIMENTS_STAMP): $(WALK_NPZ) stages/experiments.py $(CONTROL_SRC) $(VALIDATE_SRC) $(SETTINGS)/BALANCE.var
	$(STAGE).experiments --robot $(ROBOT) $(if $(BALANCE),--balance) $(Q)

raw: $(VENV)/.installed ## regenerate the synthetic default data in raw/ (byte for byte)
	$(STAGE).raw $(Q)

# one pytest worker per core, at most 4 (each worker builds the session fixtures once); a test module stays on
# one worker, so its module fixtures are built once
TEST_JOBS ?= $(shell n=$$(nproc 2>/dev/null || echo 1); echo $$(( n < 4 ? n : 4 )))
# one BLAS/OpenMP thread per worker: two workers' spinning BLAS threads on two cores cost more than they gain
test: $(VENV)/.installed ## run the tests (TEST_JOBS=1: in one process)
	OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 $(PYTHON) -m pytest -q -n $(TEST_JOBS) --dist loadfile --durations=25

# the archive benchmark builds archives of ARCHIVE_SIZES trials (default 50,100,200,400: hours on 2 cores)
bench: $(VENV)/.installed ## run the benchmarks and print a table (ARCHIVE_SIZES=20,40: a smaller archive benchmark)
	$(PYTHON) -m bench $(Q) $(if $(ARCHIVE_SIZES),--sizes $(ARCHIVE_SIZES))

# the report is rebuilt with the table whatever the outcome; the survey's status (1: a run failed) is make's
survey: $(VENV)/.installed ## retarget every capture of SURVEY_DATA onto SURVEY_ROBOTS → processed/survey/, then the report
	$(STAGE).survey $(SURVEY_DATA) --robot $(SURVEY_ROBOTS) --height 1.75 --mass 70 --jobs $(SURVEY_JOBS) $(Q); \
	rc=$$?; $(MAKE) report || exit $$?; exit $$rc

clean: ## remove generated artifacts (processed/, reports/), keep .venv
	rm -rf processed reports
