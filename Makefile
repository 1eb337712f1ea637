# Developer entry points. `make test` is what CI runs; `make reproduce` is the main job.
SHELL := /bin/bash
VENV ?= .venv
PY := $(VENV)/bin/python
# Single-threaded linear algebra: threads were measured slower for tall products on 2-core machines.
export OPENBLAS_NUM_THREADS := 1
export RAYON_NUM_THREADS ?= 2
export PYO3_PYTHON := $(abspath $(PY))

.PHONY: test lint fmt test-rust test-python test-wheel wheel build-dev venv reproduce quick protocol bench bench-python bench-sippy fuzz soak clean

## Everything CI checks: formatting, clippy, Rust tests, Python build + tests + stub check, and the
## wheel and sdist installed into clean virtualenvs.
test: lint test-rust test-python test-wheel

venv: $(VENV)/.installed
$(VENV)/.installed: requirements-dev.txt
	python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-dev.txt
	touch $@

lint: venv
	cargo fmt --all -- --check
	cargo clippy --workspace --all-targets --locked -- -D warnings

fmt:
	cargo fmt --all

test-rust:
	cargo test --release --locked

build-dev: venv
	rm -f python/cvasoccer/_cvasoccer.cpython-*.so  # a pre-abi3 build would shadow the abi3 one
	VIRTUAL_ENV=$(abspath $(VENV)) $(VENV)/bin/maturin develop --release --quiet --locked

test-python: build-dev
	$(PY) -m pytest -q
	$(PY) -m mypy
	$(PY) -m mypy.stubtest cvasoccer._cvasoccer --allowlist tests/stubtest-allowlist.txt

## An abi3 wheel (CPython >= 3.10) and an sdist in dist/.
wheel: venv
	rm -rf dist
	$(VENV)/bin/maturin build --release --locked --quiet --out dist
	$(VENV)/bin/maturin sdist --out dist

## Each installed into a clean virtualenv with its declared dependencies; a smoke test in each.
test-wheel: wheel
	CARGO_TARGET_DIR=$(abspath target) scripts/test_wheel.sh dist

## The paper's experiments on built-in defaults; writes results/.
reproduce:
	cargo run --release --locked -p cvasoccer-experiments --bin reproduce

quick:
	cargo run --release --locked -p cvasoccer-experiments --bin reproduce -- --quick --out results/quick

## The whole protocol: every state kind and the true-state reference in both settings, the
## paper's recipe and Fig. 6 over ten pairs of learners, on the report seeds.
protocol:
	cargo run --release --locked -p cvasoccer-experiments --bin reproduce -- --protocol --out results/protocol

bench:
	cargo bench --locked -p cvasoccer-benches

bench-python: venv
	VIRTUAL_ENV=$(abspath $(VENV)) $(VENV)/bin/maturin develop --release --quiet --locked
	$(PY) scripts/bench_numpy_cva.py
	$(PY) scripts/bench_python_world.py
	$(PY) scripts/bench_vector_env.py

## cvasoccer against SIPPY's CVA on known-order systems (installs sippy-unipi into the venv).
bench-sippy: venv
	VIRTUAL_ENV=$(abspath $(VENV)) $(VENV)/bin/maturin develop --release --quiet --locked
	$(PY) -m pip install --quiet --disable-pip-version-check sippy-unipi==1.0.1
	$(PY) scripts/bench_sippy.py $(ARGS)

## Longer property-based and mutation runs than `make test`'s (Hypothesis, snapshot mutations).
fuzz: build-dev
	CVASOCCER_HYPOTHESIS=fuzz $(PY) -m pytest -q tests/python/test_fuzz.py
	CVASOCCER_FUZZ_CASES=100000 cargo test --release --locked -p cvasoccer-sim --test snapshot_safety --test mutated_configs -- --nocapture

## 10 million world steps with both cameras: steps/s, non-finite states, escapes, wall overlap.
soak:
	cargo run --release --locked -p cvasoccer-experiments --bin soak -- $(ARGS)

clean:
	cargo clean
	rm -rf $(VENV)
