# Two-command contract: `make paper` and `make test` each create .venv on first use.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
OUT    ?= paper-out

.PHONY: paper test lint bench clean venv

venv: $(STAMP)

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	@touch $(STAMP)

paper: $(STAMP)
	$(VENV)/bin/usvtrack paper --out $(OUT) --overwrite

test: $(STAMP)
	$(PY) -m ruff check src tests benchmarks examples
	$(PY) -m pytest

lint: $(STAMP)
	$(PY) -m ruff check src tests benchmarks examples

bench: $(STAMP)
	$(PY) benchmarks/bench.py --baseline benchmarks/baseline.json
	$(PY) benchmarks/vector_math.py
	$(PY) benchmarks/compile.py

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache build src/*.egg-info
