"""Phrase vectors kept beside `classes.yaml`, so loading a map does not re-embed its phrases.

Embedding the ~250 phrases of the FIIR map takes seconds on a loaded CPU, far over the 1 s load
budget; the vectors depend only on the model and the text, so `classes.vectors.npz` stores them
(`sasctl env embed DIR` writes it; the bundled map ships it). A phrase missing from the file,
or a file made by another model, is embedded at load time instead: stale vectors never answer.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sasctl.fileio import write_atomic

if TYPE_CHECKING:
    from sasctl.resolve.semantic.encoder import Encoder, Vectors

FILE_NAME = "classes.vectors.npz"
# Texts handed to `Encoder.encode` at a time (here and in `SemanticStep.embed`). With int8
# compute, the default, the encoder still runs each text as its own model call (a text's
# vector must not depend on its batch-mates); for the fp32 graph, longer batches padded more
# and ran slower per phrase.
BATCH = 16


def store_path(vocabulary_file: Path) -> Path:
    """The vector file beside a `classes.yaml`."""
    return vocabulary_file.with_name(FILE_NAME)


def read_store(path: Path, model_id: str) -> dict[str, Any]:
    """text -> vector from a store written for `model_id`; empty when absent or another model."""
    import numpy as np

    try:
        with np.load(path, allow_pickle=False) as z:
            if str(z["model_id"]) != model_id:
                return {}
            texts, vectors = z["texts"], z["vectors"]
    except (OSError, KeyError, ValueError):
        return {}
    return {str(t): vectors[i] for i, t in enumerate(texts)}


def embed(encoder: Encoder, texts: Sequence[str], known: dict[str, Any]) -> Vectors:
    """One row per text: stored vectors where known, the rest embedded now (and remembered)."""
    import numpy as np

    missing = [t for t in dict.fromkeys(texts) if t not in known]
    for i in range(0, len(missing), BATCH):
        chunk = missing[i : i + BATCH]
        for t, v in zip(chunk, encoder.encode(chunk), strict=True):
            known[t] = v
    if not texts:
        return np.zeros((0, 384), dtype=np.float32)
    out: Vectors = np.stack([known[t] for t in texts]).astype(np.float32)
    return out


def write_store(path: Path, model_id: str, texts: Sequence[str], vectors: Vectors) -> None:
    """Write the store atomically (sorted texts, so reruns are byte-identical)."""
    import io

    import numpy as np

    order = sorted(range(len(texts)), key=lambda i: texts[i])
    buf = io.BytesIO()
    np.savez(
        buf,
        model_id=np.array(model_id),
        texts=np.array([texts[i] for i in order]),
        vectors=vectors[order].astype(np.float32),
    )
    write_atomic(path, buf.getvalue())
