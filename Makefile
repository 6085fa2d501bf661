# Two commands do all the set-up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.trailblaze-installed

# A quiet install: no echo of the commands, and pip at -qq (errors only), which also hides the
# notice setuptools prints on every editable install. What the package ships is checked
# elsewhere (tests/test_architecture.py; scripts/check_install.sh fails on a build warning).
# CPU torch first: a bare `torch` requirement would pull a multi-GB CUDA build.
$(STAMP): pyproject.toml Makefile
	@$(PYTHON) -m venv $(VENV)
	@$(BIN)/python -m pip install -qq --upgrade pip
	@$(BIN)/python -m pip install -qq torch==2.13.0
	@$(BIN)/python -m pip install -qq -e ".[dev,ray]"
	@touch $(STAMP)

.PHONY: install demo test lint bench
install: $(STAMP)

demo: $(STAMP)
	$(BIN)/trailblaze run scenarios/quick.yaml --rrd runs/demo.rrd --summary runs/demo.json

test: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 tests

lint: $(STAMP)
	$(BIN)/ruff check trailblaze policy sim tests scripts

bench: $(STAMP)
	$(BIN)/trailblaze bench
