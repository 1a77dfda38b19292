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
	$(BIN)/sasctl stats report $(DATA) --out $(DEMO)/report --digests $(DATA)/memory
	@echo "report: $(DEMO)/report/report.md (figures in $(DEMO)/report/figures/)"
	@# L3b and the learning cycle (issue 7): the exact prompt, then Table 10 against a
	@# loopback fake Ollama answering with the authors' real replies (0.2 s per inference).
	@rm -rf $(DEMO)/vlm && mkdir -p $(DEMO)/vlm
	$(BIN)/sasctl vlm prompt "Take me somewhere I can sit and relax" --digest $(DATA)/memory/memory_digest_97241265.json --pose 2.29,1.63,3.03 > $(DEMO)/vlm/prompt.txt
	@echo "prompt: $(DEMO)/vlm/prompt.txt ($$(wc -l < $(DEMO)/vlm/prompt.txt) lines, six sections)"
	@for i in 1 2 3 4 5 6 7; do echo "Take me somewhere I can sit and relax"; done > $(DEMO)/vlm/c.txt
	@printf 'Take me somewhere I can sit and relax\nTake me somewhere quiet to sit and relax\n' > $(DEMO)/vlm/b.txt
	@set -e; $(BIN)/sasctl vlm fake-ollama fixtures/vlm/sit_and_relax.jsonl --delay 0.2 > $(DEMO)/vlm/fake.out & pid=$$!; \
	trap "kill $$pid" EXIT; until grep -q ollama:// $(DEMO)/vlm/fake.out 2>/dev/null; do sleep 0.1; done; \
	vlm=$$(grep -o 'ollama://[^ ]*' $(DEMO)/vlm/fake.out); set -x; \
	$(BIN)/sasctl run --platform xplorer-c --vlm $$vlm --logs $(DEMO)/vlm/session_a --file $(DEMO)/vlm/c.txt; \
	$(BIN)/sasctl refresh $(DEMO)/vlm/session_a --memory $(DEMO)/vlm/memory; \
	$(BIN)/sasctl run --platform xplorer-b --vlm $$vlm --digest $(DEMO)/vlm/memory/memory_digest.json --logs $(DEMO)/vlm/session_b --file $(DEMO)/vlm/b.txt
	$(BIN)/sasctl stats latency $(DEMO)/vlm

bench: setup
	$(PY) -m bench

golden: setup
	$(PY) -m tests.golden

clean:
	rm -rf $(VENV) $(DEMO) bench/_data
