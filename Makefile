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
	$(BIN)/sasctl resolve "go to lab_cb204"
	$(BIN)/sasctl resolve "Take me to the closest plant" --pose 2.2,4.8,0
	$(BIN)/sasctl resolve "go to a place to take a short break for personal needs" --digest $(DATA)/memory/memory_digest_97241265.json --explain
	$(BIN)/sasctl resolve "nu mă duce la toaletă" --digest $(DATA)/memory/memory_digest_97241265.json
	printf 'go to node 7\nanywhere except cb204\nTake me somewhere I can sit and relax\n' > $(DEMO)/instructions.txt
	$(BIN)/sasctl resolve --file $(DEMO)/instructions.txt --digest $(DATA)/memory/memory_digest_97241265.json --format json > $(DEMO)/resolve.jsonl
	$(BIN)/sasctl resolve --replay $(DATA) --digests $(DATA)/memory --format json > $(DEMO)/replay.json
	$(BIN)/sasctl resolve --replay $(DATA) --digests $(DATA)/memory
	$(BIN)/sasctl stats funnel $(DATA)
	$(BIN)/sasctl stats report $(DATA) --out $(DEMO)/report --digests $(DATA)/memory
	@echo "report: $(DEMO)/report/report.md (figures in $(DEMO)/report/figures/)"
	@rm -rf $(DEMO)/mission
	$(BIN)/sasctl run --platform xplorer-c --seed 7 --digest $(DATA)/memory/memory_digest_97241265.json --logs $(DEMO)/mission/logs --file fixtures/missions/demo.txt
	$(BIN)/sasctl run --platform xplorer-b --seed 8 --digest $(DATA)/memory/memory_digest_97241265.json --logs $(DEMO)/mission/logs --file fixtures/missions/demo.txt -q
	$(BIN)/sasctl validate $(DEMO)/mission/logs
	$(BIN)/sasctl extract $(DEMO)/mission/logs --out $(DEMO)/mission/memory --platforms xplorer-b,xplorer-c
	$(BIN)/sasctl digest $(DEMO)/mission/memory
	$(BIN)/sasctl stats funnel $(DEMO)/mission/logs

bench: setup
	$(PY) -m bench

golden: setup
	$(PY) -m tests.golden

clean:
	rm -rf $(VENV) $(DEMO) bench/_data
