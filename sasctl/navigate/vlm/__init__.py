"""L3b's vision-language model: prompts (§4.3), distrustful parsing, Ollama / replay backends.

Everything here sits behind `sasctl.navigate.types.VlmBackend`; `l3b.py` and `confirm.py` use
it, and `spec.py` turns a `--vlm` option into a backend.
"""
