# Taratura — the two commands are `make run` and `make test`; both set up what is missing.
# `make check` is the inner loop (lint, unit tests, the fast black-box tests), `make bench`
# prints the benchmarks that carry the README's figures.
SHELL := /bin/bash
CARGO ?= cargo
LISTEN ?= 127.0.0.1:8025
HOST := --workspace --exclude taratura-frontend
# The tests build everything once, in the release profile: the test binaries, the server they
# start (target/release/taratura, built with the tests' features) and clippy's build scripts
# and macros share one compiled dependency graph. cargo-nextest runs each test in a process of
# its own, many at a time (.config/nextest.toml), and writes a JUnit report that
# scripts/slowest reads.
NEXTEST := $(CARGO) nextest run --release --cargo-quiet
export TARATURA_BIN := $(CURDIR)/target/release/taratura

.PHONY: setup ui build run test check lint fmt bench clean

setup:
	@scripts/setup

# The front end bundle (dist/), optimised; the server embeds it in release builds. Rebuilt only
# when its sources change, so that an unchanged bundle does not relink the server.
UI_SOURCES := $(shell find frontend shared/src -type f) shared/Cargo.toml Trunk.toml Cargo.lock

dist/index.html: $(UI_SOURCES) | setup
	@echo "== building the front end (trunk, wasm32) =="
	@time scripts/with-wasm trunk build --release

ui: setup dist/index.html

build: ui
	@echo "== building target/release/taratura =="
	@time $(CARGO) build --release -p taratura-server
	@ls -l target/release/taratura dist/*.wasm

run: build
	target/release/taratura serve --simulate --listen $(LISTEN)

# Host clippy in the release profile (its build scripts and proc macros are the tests' own);
# the front end's with the wasm toolchain, in the profile Trunk builds with.
lint: ui
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --release $(HOST) --all-targets -- -D warnings
	scripts/with-wasm clippy

test: ui
	@echo "== lint =="
	@time $(MAKE) --no-print-directory lint
	@echo "== tests (unit, integration, browser) =="
	@time $(NEXTEST) $(HOST); status=$$?; scripts/slowest || true; exit $$status
	@echo "== the browser's decoders of the shared types (lean-decode) =="
	$(NEXTEST) --profile lean-decode -p taratura-shared --features lean-decode --lib --test json_contract

# The inner loop: lint, the unit tests, and the black-box tests that take seconds (no browser,
# no whole calibration; the `check` profile in .config/nextest.toml names what is left out).
check: ui
	@$(MAKE) --no-print-directory lint
	@$(NEXTEST) --profile check $(HOST); status=$$?; scripts/slowest 5 target/nextest/check/junit.xml || true; exit $$status

# The benchmarks behind the README's figures, each beside its goal (scripts/bench).
bench: ui
	@scripts/bench/run

fmt:
	$(CARGO) fmt --all

clean:
	rm -rf target dist
