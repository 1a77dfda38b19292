# sasctl — two commands: `make demo` and `make test`. Everything else is a building block.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
PY     := $(BIN)/python
DATA   := fixtures/dataset/data
DEMO   := demo-out

.PHONY: setup test lint typecheck pytest demo bench golden clean

setup: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -qq --upgrade pip
	$(PY) -m pip install -qq -e '.[dev]'
	@touch $@

lint: setup
	$(BIN)/ruff check sasctl tests bench
	$(BIN)/ruff format --check sasctl tests bench

typecheck: setup
	$(BIN)/mypy sasctl

pytest: setup
	$(BIN)/pytest -q

test: lint typecheck pytest

demo: setup
	@mkdir -p $(DEMO)
	$(BIN)/sasctl validate $(DATA)
	$(BIN)/sasctl stats funnel $(DATA)
	$(BIN)/sasctl stats report $(DATA) --out $(DEMO)/report
	@echo "report: $(DEMO)/report/report.md (figures in $(DEMO)/report/figures/)"

bench: setup
	$(PY) -m bench

golden: setup
	$(PY) -m tests.golden

clean:
	rm -rf $(VENV) $(DEMO) bench/_data
