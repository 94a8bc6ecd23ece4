# contactgym: the two commands are `make run` and `make test`.
#
#   make run    set up .venv (runtime dependencies), build the Rust extension in
#               release mode into it, then train PPO on WallReach-v0 and evaluate
#               it against the baselines (runs/latest/eval.json)
#   make test   the same with the test dependencies, then `cargo test --workspace`
#               and pytest
#
# MuJoCo (the second physics backend, cargo feature `mujoco` of contactgym-sim, on by
# default) is the libmujoco.so.3.17.0 of the `mujoco` wheel in .venv: `mujoco-lib`
# links it as .venv/mujoco-lib/libmujoco.so for mujoco-rs's build script
# (MUJOCO_DYNAMIC_LINK_DIR); test binaries find it through LD_LIBRARY_PATH, the Python
# extension through its rpath.
#
# Helper targets: seeds (train and evaluate over training seeds), venv, build, bench,
# clean. Everything Python lives in .venv; dependencies come from PyPI. Stamp files
# in .venv/.stamps record what has been installed, so a second run does not
# reinstall (they are redone when pyproject.toml changes). Cargo builds into target/
# (or $CARGO_TARGET_DIR).

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := help

PYTHON  ?= python3
VENV    := .venv
PY      := $(VENV)/bin/python
PKG     := envs/contactgym
STAMPS  := $(VENV)/.stamps

# Keep in step with pyproject.toml ([build-system], dependencies, the `ray` and `test` extras).
# Ray (`evaluate.py --ray`, `agents/train_rllib.py`; ~310 MB installed with its dependencies, RLlib's 374 MB of
# pandas, pyarrow and scipy on top) is pinned: a driver and every node of its cluster must run the same
# version. Its `rllib` extra pins gymnasium==1.2.2, which the resolver then picks for `gymnasium>=1.0`.
RUN_DEPS  := "maturin>=1.5,<2" "numpy>=1.24" "gymnasium>=1.0" "stable-baselines3>=2.3" "sb3-contrib>=2.3" \
             "torch>=2.2" "tensorboard>=2.14" "tqdm>=4.60" "rich>=13" "pyyaml>=6" "matplotlib>=3.7" \
             "imageio>=2.31" "imageio-ffmpeg>=0.4.9" "mujoco==3.17.0" "ray[default,rllib]==2.61.0"
TEST_DEPS := "pytest>=7" "pin>=3" "example-robot-data>=4"

# The extension is built against the venv's interpreter, by cargo and by maturin.
export PYO3_PYTHON := $(abspath $(PY))

# mujoco-rs links -lmujoco from MUJOCO_DYNAMIC_LINK_DIR; the binaries load it by its
# soname, libmujoco.so.3.17.0, from the same directory.
MUJOCO_LIB := $(abspath $(VENV))/mujoco-lib
export MUJOCO_DYNAMIC_LINK_DIR := $(MUJOCO_LIB)
export LD_LIBRARY_PATH := $(MUJOCO_LIB)$(if $(LD_LIBRARY_PATH),:$(LD_LIBRARY_PATH))

BENCH_SECONDS ?= 1.0

.PHONY: help run test seeds venv mujoco-lib build bench clean

help:
	@echo "make run    set up .venv, build the extension (release), train + evaluate PPO on WallReach-v0"
	@echo "make test   set up .venv with test deps, build, cargo test --workspace, pytest"
	@echo "make seeds ENV=Brace-v0 [ALGO=maskable_ppo SEEDS='0 1 2' PHYSICS=mujoco EPISODES=100]"
	@echo "           train on each seed, evaluate them and the baselines, draw the learning curves"
	@echo "make venv | build | bench [BENCH_SECONDS=s] | clean"

# ---------------------------------------------------------------- environment
$(PY):
	$(PYTHON) -m venv $(VENV)

$(STAMPS)/pip: | $(PY)
	$(PY) -m pip install --upgrade pip
	@mkdir -p $(STAMPS) && touch $@

$(STAMPS)/run-deps: $(STAMPS)/pip pyproject.toml
	$(PY) -m pip install $(RUN_DEPS)
	@touch $@

$(STAMPS)/test-deps: $(STAMPS)/run-deps pyproject.toml
	$(PY) -m pip install $(TEST_DEPS)
	@touch $@

venv: $(STAMPS)/run-deps

# The wheel ships libmujoco.so.3.17.0 only; the linker needs the plain name.
$(STAMPS)/mujoco-lib: $(STAMPS)/run-deps
	lib=$$($(PY) -c 'import mujoco, os; assert mujoco.__version__ == "3.17.0", mujoco.__version__; print(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so.3.17.0"))'); \
	    test -f "$$lib"; mkdir -p $(MUJOCO_LIB); \
	    ln -sf "$$lib" $(MUJOCO_LIB)/libmujoco.so; ln -sf "$$lib" $(MUJOCO_LIB)/libmujoco.so.3.17.0
	@touch $@

mujoco-lib: $(STAMPS)/mujoco-lib

# ---------------------------------------------------------------- build
# Always handed to maturin: cargo decides what is out of date.
# The rustc arguments after `--` apply to the extension crate only: its run path
# finds libmujoco.so.3.17.0 without LD_LIBRARY_PATH, in the package's _mujoco/ (a link
# to the wheel's library) and, if that is missing, in _mujoco_stub/: the project's
# stand-in (rust/mujoco-stub), with which the extension loads, rapier works and the
# MuJoCo engine says what to install.
build: $(STAMPS)/run-deps $(STAMPS)/mujoco-lib
	cargo build --release -p contactgym-mujoco-stub
	mkdir -p $(PKG)/_mujoco $(PKG)/_mujoco_stub
	ln -sf $(MUJOCO_LIB)/libmujoco.so.3.17.0 $(PKG)/_mujoco/libmujoco.so.3.17.0
	cp "$${CARGO_TARGET_DIR:-target}/release/libcontactgym_mujoco_stub.so" $(PKG)/_mujoco_stub/libmujoco.so.3.17.0
	VIRTUAL_ENV=$(abspath $(VENV)) $(VENV)/bin/maturin develop --release -- -C 'link-arg=-Wl,-rpath,$$ORIGIN/_mujoco:$$ORIGIN/_mujoco_stub'

# ---------------------------------------------------------------- run
# The main job: train PPO on WallReach-v0 within its default budget
# (agents/hyperparams/ppo.yml: on MuJoCo), then evaluate it and the scripted
# baselines on EPISODES held-out seeds on both engines (rapier, MuJoCo); the
# table is printed and the report written to runs/latest/eval.json.
EPISODES ?= 100
run: build
	$(PY) agents/train.py --algo ppo --env contactgym/WallReach-v0
	$(PY) agents/evaluate.py --env contactgym/WallReach-v0 --model runs/latest/model.zip \
	    --episodes $(EPISODES) --physics rapier,mujoco --out runs/latest/eval.json

# ---------------------------------------------------------------- seeds
# Train ALGO on ENV once per training seed of SEEDS, one after the other
# (runs/<ALGO>_<ENV>_s<seed>; the budget is agents/hyperparams/<ALGO>.yml's), then
# evaluate the trained agents and the baselines on EPISODES held-out seeds on PHYSICS
# (the IQM over the seeds and its interval; runs/<ALGO>_<ENV>_seeds.json) and draw
# the learning curves (runs/<ALGO>_<ENV>_learning_curve.png).
ENV     ?= WallReach-v0
ALGO    ?= maskable_ppo
SEEDS   ?= 0 1 2
PHYSICS ?= mujoco
RUN      = $(ALGO)_$(ENV)
seeds: build
	for s in $(SEEDS); do $(PY) agents/train.py --algo $(ALGO) --env contactgym/$(ENV) --seed $$s --name $(RUN)_s$$s; done
	$(PY) agents/evaluate.py --env contactgym/$(ENV) --algo $(ALGO) --model 'runs/$(RUN)_s{seed}/model.zip' \
	    --seeds $(SEEDS) --episodes $(EPISODES) --physics $(PHYSICS) --out runs/$(RUN)_seeds.json
	$(VENV)/bin/contactgym curves '$(ALGO)=runs/$(RUN)_s{seed}' --seeds $(SEEDS) --out runs/$(RUN)_learning_curve.png

bench: build
	$(VENV)/bin/contactgym bench --seconds $(BENCH_SECONDS)

# ---------------------------------------------------------------- test
test: $(STAMPS)/test-deps build
	cargo test --workspace
	$(PY) -m pytest -q tests

# ---------------------------------------------------------------- clean
clean:
	cargo clean
	rm -rf $(VENV) $(PKG)/_core*.so $(PKG)/_mujoco $(PKG)/_mujoco_stub
	find envs tests -name __pycache__ -type d -prune -exec rm -rf {} +
