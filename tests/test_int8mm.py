"""The int8-compute rewrite of the shipped MiniLM (sasctl/resolve/semantic/int8mm.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bench.semantic_eval import load_items
from sasctl.resolve.semantic import int8mm
from sasctl.resolve.semantic.encoder import INT8MM_ID, MODEL_ID, Encoder, model_file


def _ops(model: bytes) -> list[str]:
    (graph,) = [v for n, _, v, _ in int8mm._fields(model) if n == 7 and isinstance(v, bytes)]
    return [
        int8mm._node(v).op_type
        for n, _, v, _ in int8mm._fields(graph)
        if n == 1 and isinstance(v, bytes)
    ]


def test_rewrite_is_deterministic_and_replaces_every_weight_matmul() -> None:
    data = model_file().read_bytes()
    once = int8mm.rewrite(data)
    assert once == int8mm.rewrite(data) and once != data
    before, after = _ops(data), _ops(once)
    # 6 layers x (query, key, value, attention output, two feed-forward): 36 weight products
    # become MatMulInteger; the 12 products of activations (attention scores) stay MatMul.
    assert after.count("MatMulInteger") == after.count("DynamicQuantizeLinear") == 36
    assert before.count("MatMul") == 48 and after.count("MatMul") == 12
    assert "MatMulInteger" not in before


def test_rewrite_refuses_what_is_not_such_a_model() -> None:
    with pytest.raises(ValueError):
        int8mm.rewrite(b"")
    for bad in (b"\x3a\x05ab", b"\x3a", b"\x0f"):  # a length past the end, cut, wire type 7
        with pytest.raises(ValueError, match="protobuf"):
            int8mm.rewrite(bad)


@pytest.fixture(scope="module")
def texts() -> list[str]:
    return [i.instruction for i in load_items()][::4]


def test_vectors_close_to_the_dequantised_graphs(texts: list[str]) -> None:
    fp32 = Encoder()
    mm = Encoder(int8_compute=True)
    assert (fp32.model_id, mm.model_id) == (MODEL_ID, INT8MM_ID)
    a, b = fp32.encode(texts), mm.encode(texts)
    cos = (a * b).sum(axis=1)
    assert float(cos.min()) >= 0.97 and not np.array_equal(a, b)


def test_cache_miss_hit_and_no_cache_give_the_same_vectors(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, texts: list[str]
) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    sample = texts[:8]
    miss = Encoder(int8_compute=True).encode(sample)
    (cached,) = (tmp_path / "sasctl").glob(f"*-mm{int8mm.VERSION}-*.onnx")
    hit = Encoder(int8_compute=True).encode(sample)
    monkeypatch.setenv("SASCTL_CACHE", "0")
    off = Encoder(int8_compute=True).encode(sample)
    assert np.array_equal(miss, hit) and np.array_equal(miss, off)
    assert cached.is_file()


def test_a_texts_vector_does_not_depend_on_what_it_is_embedded_with(texts: list[str]) -> None:
    enc = Encoder(int8_compute=True)
    alone = np.concatenate([enc.encode([t]) for t in texts[:6]])
    assert np.array_equal(enc.encode(texts[:6]), alone)
    padded = enc.encode([*texts[3:6], "a much longer text, so the others are padded " * 4])
    assert np.array_equal(padded[:3], alone[3:6])
