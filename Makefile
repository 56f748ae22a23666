# activepi — two commands on a fresh machine: `make run` and `make test`.

DEBIAN_PACKAGES := libode-dev libclang-dev pkg-config libfontconfig1-dev libfreetype-dev fonts-dejavu-core
# The Python package (docs/python.md): Debian's Python for the venv and libpython, and pyode for
# the benchmark's plain implementation of the scene.
PYTHON_DEBIAN_PACKAGES := python3-venv python3-dev python3-pyode
PYTHON_PACKAGES := "maturin[patchelf]>=1.9,<2" "gymnasium>=1.0,<2" "numpy>=1.24" "pytest>=7" "pandas>=1.5"
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
BIN := target/release/activepi
VENV := .venv
# Every build of the Python crate uses the venv's interpreter (Debian's python3, 3.11).
PYO3 := PYO3_PYTHON=$(CURDIR)/$(VENV)/bin/python

.PHONY: deps python-deps build run test lint core python python-test wheel slurm-test bench results study

# Installs the Debian packages of $(1) that are missing.
define install_missing
	@missing=$$(for p in $(1); do dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
		echo "installing Debian packages:" $$missing; \
		$(SUDO) apt-get update -qq && $(SUDO) apt-get install -y -qq $$missing; \
	fi
endef

## deps: install the Debian packages the build needs, only when some are missing
deps:
	$(call install_missing,$(DEBIAN_PACKAGES))

## python-deps: the Debian packages the Python package needs besides those of deps
python-deps: deps
	$(call install_missing,$(PYTHON_DEBIAN_PACKAGES))

## build: release build of the command-line tool
build: deps
	cargo build --release --locked

## run: the main job, the paper-scale batting reproduction (Figure 6) into results/batting-fig6
run: build
	$(BIN) batting fig6 --out results/batting-fig6 --force

## test: the whole test suite: lints, the learning core alone, unit, property, CLI and regression
## tests, doctests, the examples, and the Python package (its crate linted and unit-tested, then pytest)
test: deps lint core
	cargo test --locked
	cargo run --locked --example custom_mdp
	cargo run --locked --example replay_swing
	cargo run --locked --example design_spectrum -- 2
	$(MAKE) python
	$(PYO3) cargo clippy -p activepi-python --all-targets --locked -- -D warnings
	$(PYO3) cargo test -p activepi-python --locked
	$(MAKE) python-test

## python: the Python package (python/, docs/python.md) built (release profile) and installed into
## .venv/, with its build and test tools (maturin, gymnasium, numpy, pytest, pandas from PyPI)
python: python-deps
	[ -x $(VENV)/bin/python ] || /usr/bin/python3 -m venv $(VENV)
	$(VENV)/bin/python -m pip install -q $(PYTHON_PACKAGES)
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH VIRTUAL_ENV=$(CURDIR)/$(VENV) $(PYO3) maturin develop --release --locked -m python/Cargo.toml

## python-test: the Python tests alone (pytest) on the package that `make python` installed; they
## compare with the CLI that `cargo test` builds (target/debug/activepi), and build it if missing
python-test:
	@[ -x $(VENV)/bin/python ] || { echo "python-test: no $(VENV)/: run make python first"; exit 1; }
	$(VENV)/bin/python -m pytest python/tests -q

## wheel: the Python package as one abi3 wheel (CPython >= 3.9, Linux x86_64) with libode and
## libccd bundled, in $(WHEELS) (docs/python.md §7.1)
## Maturin's repair patches the library in target/maturin/, a hard link of cargo's own artifact, in
## place: both are removed before and after, so that cargo links afresh and `make python` never
## installs a library patched for the wheel.
WHEELS := target/wheels
PATCHED := target/maturin/lib_activepi.so target/release/deps/lib_activepi.so
wheel: python-deps
	[ -x $(VENV)/bin/maturin ] || $(MAKE) python
	rm -f $(PATCHED)
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH $(PYO3) maturin build --release --locked -m python/Cargo.toml --out $(WHEELS)
	rm -f $(PATCHED)

## lint: formatting, clippy (all targets, and the physics feature without plots) and the API docs, each with warnings as errors
lint: deps
	cargo fmt --check
	cargo clippy --all-targets --locked -- -D warnings
	cargo clippy --lib --locked --no-default-features --features physics -- -D warnings
	RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --locked

## core: the learning core as a library user with `default-features = false` builds it (no ODE,
## bindgen, clap or plotters): linted, unit- and doc-tested, and running the custom-MDP example
core:
	cargo clippy --lib --locked --no-default-features -- -D warnings
	cargo test --lib --locked --no-default-features
	cargo test --doc --locked --no-default-features
	cargo run --locked --no-default-features --example custom_mdp

## slurm-test: the README's Slurm recipe (job array, SIGKILL, requeue with --resume, merge) on a one-node cluster started here
slurm-test: deps
	tests/slurm/test.sh

## bench: wall-time benchmark of the paper-scale experiments, physics included
bench: build
	$(BIN) batting bench
	$(BIN) bench --fig6

## results: regenerate every stored result (CI-scale regression files and paper-scale runs)
results: build
	$(BIN) regress --update
	$(BIN) chain fig23 --out results/chain-fig23 --force
	$(BIN) chain fig4 --out results/chain-fig4 --force
	$(BIN) batting fig6 --out results/batting-fig6 --force

## study: the batting study of docs/batting-study.md (every run of studies/batting/run.sh) into results/studies/batting
study: build
	studies/batting/run.sh
