"""The L3a semantic step: sentence embeddings over the map's own knowledge, with abstention.

`wordpiece` tokenises as BERT does, `encoder` runs the bundled MiniLM ONNX file (loaded lazily,
only when Steps 0-6 fail), `affordances` turns a map's POIs and `classes.yaml` into documents,
and `step` scores an instruction against them and decides whether to answer.
"""
