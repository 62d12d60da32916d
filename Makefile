# Taratura — the two commands are `make run` and `make test`; both set up what is missing.
SHELL := /bin/bash
CARGO ?= cargo
LISTEN ?= 127.0.0.1:8025

.PHONY: setup ui build run test lint fmt clean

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

lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --exclude taratura-frontend --all-targets -- -D warnings
	scripts/with-wasm clippy

test: build
	@echo "== lint =="
	@$(MAKE) --no-print-directory lint
	@echo "== tests (unit, integration, browser) =="
	TARATURA_BIN=$(CURDIR)/target/release/taratura $(CARGO) test --workspace --exclude taratura-frontend
	@echo "== the browser's decoders of the shared types (lean-decode) =="
	$(CARGO) test -p taratura-shared --features lean-decode --lib --test json_contract

fmt:
	$(CARGO) fmt --all

clean:
	rm -rf target dist
