"""The int8 MiniLM rewritten to multiply in int8, read and written as raw protobuf.

The shipped model stores each weight matrix as int8 with a per-column scale and multiplies by
`MatMul(x, Cast(Wq) * scale)`: onnxruntime folds that into a 384x1536-ish fp32 matrix per layer,
42 MB streamed from memory on every call, which is most of the semantic step's time. Quantising
the activations instead (`DynamicQuantizeLinear(x)`, then `MatMulInteger(xq, Wq, xz)` and the
product of the two scales) reads the 11 MB of int8 weights as they are: ~1.8x faster per call.

The ONNX file is a protobuf message; this edits only what the rewrite touches (graph nodes, and
initializers left unused) on the wire format and copies every other field byte for byte, so no
`onnx` package is needed at run time. The output depends only on the input bytes (same bytes in,
same bytes out). Field numbers are onnx.proto3's (ModelProto.graph 7; GraphProto.node 1,
initializer 5, output 12; NodeProto input 1, output 2, name 3, op_type 4, attribute 5;
TensorProto dims 1, data_type 2, name 8; ValueInfoProto name 1).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

# Bumped whenever the rewrite's output changes, so a cached graph of an older rewrite is unused.
VERSION = 1
SUFFIX = "+int8mm"  # appended to the model id: stats/replay tell the two graphs' answers apart

_GRAPH, _NODE, _INITIALIZER, _OUTPUT = 7, 1, 5, 12
_INT8, _FLOAT, _ATTR_INT = 3, 1, 2


def _varint(buf: bytes, pos: int) -> tuple[int, int]:
    shift = value = 0
    while True:
        if pos >= len(buf):
            raise ValueError("protobuf truncated in a varint")
        b = buf[pos]
        pos += 1
        value |= (b & 0x7F) << shift
        if b < 0x80:
            return value, pos
        shift += 7


def _fields(buf: bytes) -> Iterator[tuple[int, int, bytes | int, bytes]]:
    """(field number, wire type, value, the field's raw bytes) of one message."""
    pos = 0
    while pos < len(buf):
        start = pos
        key, pos = _varint(buf, pos)
        number, wire = key >> 3, key & 7
        value: bytes | int
        if wire == 0:
            value, pos = _varint(buf, pos)
        elif wire == 2:
            size, pos = _varint(buf, pos)
            value, pos = buf[pos : pos + size], pos + size
        elif wire in (1, 5):
            size = 8 if wire == 1 else 4
            value, pos = buf[pos : pos + size], pos + size
        else:
            raise ValueError(f"protobuf wire type {wire} at byte {start}")
        if pos > len(buf):
            raise ValueError(f"protobuf field {number} at byte {start} runs past the end")
        yield number, wire, value, buf[start:pos]


def _strings(message: bytes, number: int) -> list[str]:
    """The values of one string field of a message."""
    return [v.decode() for n, _, v, _ in _fields(message) if n == number and isinstance(v, bytes)]


def _put_varint(value: int) -> bytes:
    out = bytearray()
    while True:
        b = value & 0x7F
        value >>= 7
        if value:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def _put(number: int, value: bytes | int) -> bytes:
    if isinstance(value, int):
        return _put_varint(number << 3) + _put_varint(value)
    return _put_varint(number << 3 | 2) + _put_varint(len(value)) + value


@dataclass
class _Node:
    op_type: str
    inputs: list[str]
    outputs: list[str]
    raw: bytes  # the whole NodeProto, re-emitted unchanged when the node is kept


def _node(raw: bytes) -> _Node:
    node = _Node("", [], [], raw)
    for number, _, value, _ in _fields(raw):
        if number == 1 and isinstance(value, bytes):
            node.inputs.append(value.decode())
        elif number == 2 and isinstance(value, bytes):
            node.outputs.append(value.decode())
        elif number == 4 and isinstance(value, bytes):
            node.op_type = value.decode()
    return node


def _new_node(op: str, name: str, inputs: list[str], outputs: list[str], to: int = 0) -> _Node:
    raw = b"".join(_put(1, i.encode()) for i in inputs)
    raw += b"".join(_put(2, o.encode()) for o in outputs)
    raw += _put(3, name.encode()) + _put(4, op.encode())
    if to:  # Cast's `to`: AttributeProto name 1, i 3, type 20 (INT)
        raw += _put(5, _put(1, b"to") + _put(3, to) + _put(20, _ATTR_INT))
    return _Node(op, inputs, outputs, raw)


@dataclass
class _Tensor:
    name: str = ""
    data_type: int = 0
    dims: list[int] = field(default_factory=list)


def _tensor(raw: bytes) -> _Tensor:
    t = _Tensor()
    for number, wire, value, _ in _fields(raw):
        if number == 8 and isinstance(value, bytes):
            t.name = value.decode()
        elif number == 2 and isinstance(value, int):
            t.data_type = value
        elif number == 1 and isinstance(value, int):
            t.dims.append(value)
        elif number == 1 and isinstance(value, bytes) and wire == 2:  # packed dims
            pos = 0
            while pos < len(value):
                d, pos = _varint(value, pos)
                t.dims.append(d)
    return t


def _integer_matmul(mm: _Node, wq: str, scale: str) -> list[_Node]:
    """MatMul(x, Cast(wq) * scale) as MatMulInteger on x quantised per call, then the scales."""
    p, x = mm.outputs[0], mm.inputs[0]
    return [
        _new_node("DynamicQuantizeLinear", p + "_dq", [x], [p + "_xq", p + "_xs", p + "_xz"]),
        _new_node("MatMulInteger", p + "_mmi", [p + "_xq", wq, p + "_xz"], [p + "_i32"]),
        _new_node("Cast", p + "_c", [p + "_i32"], [p + "_f"], to=_FLOAT),
        _new_node("Mul", p + "_m1", [p + "_xs", scale], [p + "_sc"]),
        _new_node("Mul", p + "_m2", [p + "_f", p + "_sc"], list(mm.outputs)),
    ]


def _rewrite_graph(graph: bytes) -> tuple[bytes, int]:
    nodes: list[_Node] = []
    inits: dict[str, tuple[_Tensor, bytes]] = {}
    outputs: set[str] = set()
    others: list[tuple[int, bytes]] = []  # every other field, in order, as it was
    for number, _, value, raw in _fields(graph):
        if number == _NODE and isinstance(value, bytes):
            nodes.append(_node(value))
        elif number == _INITIALIZER and isinstance(value, bytes):
            t = _tensor(value)
            inits[t.name] = (t, raw)
        else:
            if number == _OUTPUT and isinstance(value, bytes):
                outputs.update(_strings(value, 1))
            others.append((number, raw))
    producer = {o: n for n in nodes for o in n.outputs}
    out: list[_Node] = []
    rewritten = 0
    for n in nodes:
        mul = producer.get(n.inputs[1]) if n.op_type == "MatMul" and len(n.inputs) == 2 else None
        cast = producer.get(mul.inputs[0]) if mul and mul.op_type == "Mul" else None
        if mul and cast and cast.op_type == "Cast" and mul.inputs[1] in inits:
            wq = inits.get(cast.inputs[0])
            # only a 2-D int8 initializer: MatMulInteger's weight; anything else stays as it was
            if wq and wq[0].data_type == _INT8 and len(wq[0].dims) == 2:
                out.extend(_integer_matmul(n, cast.inputs[0], mul.inputs[1]))
                rewritten += 1
                continue
        out.append(n)
    while True:  # drop the Cast/Mul chains nothing reads any more
        used = {i for n in out for i in n.inputs} | outputs
        kept = [n for n in out if any(o in used for o in n.outputs)]
        if len(kept) == len(out):
            break
        out = kept
    used = {i for n in out for i in n.inputs}
    body = b"".join(_put(_NODE, n.raw) for n in out)
    body += b"".join(raw for name, (_, raw) in inits.items() if name in used)
    body += b"".join(raw for _, raw in others)
    return body, rewritten


def rewrite(model: bytes) -> bytes:
    """The model with every int8-weight MatMul computed as MatMulInteger (see the module doc).

    Raises ValueError when the bytes are not such a model (no MatMul rewritten)."""
    parts: list[bytes] = []
    total = 0
    for number, _, value, raw in _fields(model):
        if number == _GRAPH and isinstance(value, bytes):
            graph, total = _rewrite_graph(value)
            parts.append(_put(_GRAPH, graph))
        else:
            parts.append(raw)
    if not total:
        raise ValueError("no int8-weight MatMul to rewrite")
    return b"".join(parts)
