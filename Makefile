# activepi — two commands on a fresh machine: `make run` and `make test`.

DEBIAN_PACKAGES := libode-dev libclang-dev pkg-config libfontconfig1-dev libfreetype-dev fonts-dejavu-core
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
BIN := target/release/activepi

.PHONY: deps build run test lint core slurm-test bench results study

## deps: install the Debian packages the build needs, only when some are missing
deps:
	@missing=$$(for p in $(DEBIAN_PACKAGES); do dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
		echo "installing Debian packages:" $$missing; \
		$(SUDO) apt-get update -qq && $(SUDO) apt-get install -y -qq $$missing; \
	fi

## build: release build of the command-line tool
build: deps
	cargo build --release --locked

## run: the main job, the paper-scale batting reproduction (Figure 6) into results/batting-fig6
run: build
	$(BIN) batting fig6 --out results/batting-fig6 --force

## test: the whole test suite: lints, the learning core alone, unit, property, CLI and regression tests, doctests, the examples
test: deps lint core
	cargo test --locked
	cargo run --locked --example custom_mdp
	cargo run --locked --example replay_swing
	cargo run --locked --example design_spectrum -- 2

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
