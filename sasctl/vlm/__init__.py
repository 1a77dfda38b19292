"""L3b as a library: prompts (§4.3, §4.4), distrustful parsing, Ollama / replay backends.

Everything here sits behind `sasctl.vlm.types.VlmBackend` and knows nothing of the navigator:
`navigate/l3b.py` and `navigate/confirm.py` use it, and `spec.py` turns a `--vlm` option into
a backend.
"""
