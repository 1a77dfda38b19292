"""What the map knows, as text: the affordance vocabulary (`classes.yaml`) and the POI documents.

`classes.yaml` lives in the map directory beside the POI GeoJSON (README "Affordances"). It is
data, checked here with one-line errors naming file and field. Every target the semantic step
can answer is a group of nodes with phrases that describe it:

- a class ("restroom": its instances' nodes; the class name and its `classes` phrases),
- an attribute group ("seating": every POI whose `seating` is true; its `attributes` phrases),
- one POI (its node; obj_id words, "<type> <class>", location description, true flags),
- a promoted example of the digest (its node; the example text: semantic Step 0),
- `not_here` (no node): places the building lacks, so "take me to the cafeteria" escalates.

`values` are not targets: words a person uses for an attribute value that tells the instances of
a class apart ("lady" for `type: women`), so a class answer picks the instance they name.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import yaml

from sasctl.env import Environment, Poi
from sasctl.errors import EnvError, located

FILE_NAME = "classes.yaml"
LANGS = ("en", "ro")
SECTIONS = ("classes", "attributes", "not_here", "values")
# libyaml's parser when PyYAML has it: the FIIR file takes ~30 ms with the pure-Python one, paid
# by every semantic-cascade process whose instruction Steps 2-6 answer.
_LOADER: Any = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
# Attribute values that carry no meaning for a person ("species: TODO" in the FIIR survey).
PLACEHOLDERS = frozenset({"todo", "tbd", "unknown", "n/a", ""})
# Attributes whose value names the object the way a person would ("women restroom", "CB204
# laboratory", "north window"); the others (floor, access, pot colour) describe, not name.
NAMING_KEYS = frozenset({"type", "room_number", "side", "entrance", "department", "use"})


@dataclass(frozen=True, slots=True)
class Vocabulary:
    """A parsed `classes.yaml`: phrases per class, per true attribute, and for absent places."""

    classes: dict[str, tuple[str, ...]]
    attributes: dict[str, tuple[str, ...]]
    not_here: tuple[str, ...]
    md5: str | None  # of the file's bytes, recorded with every semantic answer
    path: Path | None
    values: dict[str, tuple[str, ...]] = field(default_factory=dict)


EMPTY = Vocabulary({}, {}, (), None, None)


def vocabulary_path(env: Environment) -> Path:
    """`classes.yaml` beside the environment's POI file (or its graph, when it has none)."""
    beside = env.files.pois if env.files.pois is not None else env.files.graph
    return beside.parent / FILE_NAME


def _lines(doc: Any) -> dict[str, int]:
    """Field path ("classes.restroom.en[2]") -> 1-based line, from a composed YAML node."""
    out: dict[str, int] = {}

    def walk(node: Any, where: str) -> None:
        out.setdefault(where, node.start_mark.line + 1)
        if isinstance(node, yaml.MappingNode):
            for key, value in node.value:
                name = f"{where}.{key.value}" if where else str(key.value)
                out[name] = key.start_mark.line + 1
                walk(value, name)
        elif isinstance(node, yaml.SequenceNode):
            for k, item in enumerate(node.value):
                walk(item, f"{where}[{k}]")

    if doc is not None:
        walk(doc, "")
    return out


class _Reader:
    """Checks one parsed `classes.yaml`; every error names the file, line and field."""

    def __init__(self, path: Path, blob: bytes) -> None:
        self.path = path
        self.blob = blob

    @cached_property
    def lines(self) -> dict[str, int]:
        """Composed only for an error or a note: a second parse costs as much as the first."""
        return _lines(yaml.compose(self.blob, Loader=_LOADER))

    def error(self, message: str, field: str) -> EnvError:
        line = self.lines.get(field) or self.lines.get(field.rsplit(".", 1)[0])
        return EnvError(located(self.path, message, line=line, field=field))

    def phrases(self, where: str, entry: Any) -> tuple[str, ...]:
        if isinstance(entry, list):
            entry = {"en": entry}
        if not isinstance(entry, dict) or not entry:
            raise self.error("expected a mapping of en/ro phrase lists", where)
        out: list[str] = []
        for lang, items in entry.items():
            field = f"{where}.{lang}"
            seen: dict[str, str] = {}  # per language: "WC" is English and Romanian
            if lang not in LANGS:
                raise self.error(f"unknown language {lang!r} (en, ro)", field)
            if not isinstance(items, list) or not items:
                raise self.error("expected a non-empty list of phrases", field)
            for k, item in enumerate(items):
                if not isinstance(item, str) or not item.strip():
                    raise self.error(f"{item!r} is not a phrase", f"{field}[{k}]")
                key = " ".join(item.casefold().split())
                if key in seen:
                    raise self.error(f"{item.strip()!r} repeats {seen[key]}", f"{field}[{k}]")
                seen[key] = f"{field}[{k}]"
                out.append(item.strip())
        return tuple(out)

    def section(self, doc: dict[str, Any], key: str) -> dict[str, tuple[str, ...]]:
        raw = doc.get(key) or {}
        if not isinstance(raw, dict):
            raise self.error("expected a mapping", key)
        return {str(name): self.phrases(f"{key}.{name}", v) for name, v in raw.items()}


def load_vocabulary(path: Path) -> Vocabulary:
    """Parse a `classes.yaml` (absent: an empty vocabulary). A class no POI has is unused: one
    file may serve several POI files (FIIR's `fire hydrant` is `fire extinguisher` in v2)."""
    try:
        blob = path.read_bytes()
    except FileNotFoundError:
        return EMPTY
    try:
        doc = yaml.load(blob, Loader=_LOADER) or {}
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = None if mark is None else mark.line + 1
        raise EnvError(located(path, f"not valid YAML ({exc})", line=line)) from None
    if not isinstance(doc, dict):
        raise EnvError(located(path, "expected a mapping with classes/attributes/not_here"))
    read = _Reader(path, blob)
    unknown = sorted(set(doc) - set(SECTIONS))
    if unknown:
        raise read.error(f"unknown section ({', '.join(SECTIONS)})", unknown[0])
    classes = read.section(doc, "classes")
    not_here = read.phrases("not_here", doc["not_here"]) if doc.get("not_here") else ()
    # A place listed as absent and as something the building has cannot be both.
    absent = {" ".join(p.casefold().split()) for p in not_here}
    for name, phrases in classes.items():
        for k, phrase in enumerate(phrases):
            if " ".join(phrase.casefold().split()) in absent:
                raise read.error(f"{phrase!r} is also under not_here", f"classes.{name}[{k}]")
    md5 = hashlib.md5(blob).hexdigest()
    attributes, values = read.section(doc, "attributes"), read.section(doc, "values")
    return Vocabulary(classes, attributes, not_here, md5, path, values)


def check_vocabulary(env: Environment) -> list[str]:
    """`env check`: load the map's `classes.yaml` (errors raise) and say which of its classes and
    attributes this map does not use. A near-miss of a class the map has is a typo: an error."""
    import difflib

    vocab = load_vocabulary(vocabulary_path(env))
    if vocab.path is None:
        return []
    read = _Reader(vocab.path, vocab.path.read_bytes())
    lines = read.lines
    have = sorted({p.class_name for p in env.pois})
    notes: list[str] = []
    for name in vocab.classes:
        if name in have:
            continue
        close = difflib.get_close_matches(name, have, n=1, cutoff=0.8)
        if close:
            raise read.error(f"no POI has class {name!r}; did you mean {close[0]!r}?",
                             f"classes.{name}")  # fmt: skip
        line = lines.get(f"classes.{name}")
        notes.append(located(vocab.path, "no POI of this map has this class (unused here)",
                             line=line, field=f"classes.{name}"))  # fmt: skip
    for key in vocab.attributes:
        if not any(attribute_true(p, key) for p in env.pois):
            where = f"attributes.{key}"
            message = f"no POI of this map has {key}: true (unused here)"
            notes.append(located(vocab.path, message, line=lines.get(where), field=where))
    named = {naming(v) for p in env.pois for k, v in p.attributes.items() if k in NAMING_KEYS}
    for value in vocab.values:
        if naming(value) not in named:
            where = f"values.{value}"
            message = f"no POI of this map has an attribute {value!r} (unused here)"
            notes.append(located(vocab.path, message, line=lines.get(where), field=where))
    return notes


def naming(value: object) -> str:
    """An attribute value as the words that name it ("women", "cb204 laboratory")."""
    return " ".join(str(value).replace("_", " ").casefold().split())


def _words(text: str) -> str:
    return text.replace("_", " ").strip()


def poi_documents(poi: Poi) -> tuple[str, ...]:
    """How a person might name one POI: from its id, class, attributes and location."""
    cls = _words(poi.class_name)
    docs = [_words(poi.obj_id), cls]
    flags: list[str] = []
    for key, value in sorted(poi.attributes.items()):
        if key == "location_description" and isinstance(value, str):
            docs.append(f"{cls}: {value}")
        elif isinstance(value, bool):
            flags.append(_words(key) if value else f"not {_words(key)}")
        elif (
            key in NAMING_KEYS
            and isinstance(value, str)
            and value.strip().lower() not in PLACEHOLDERS
        ):
            docs.append(f"{_words(value)} {cls}")
    if flags:
        docs.append(f"{cls} that is " + ", ".join(flags))
    return tuple(dict.fromkeys(docs))


def attribute_true(poi: Poi, key: str) -> bool:
    """True when the POI's attribute is a true flag; `use: resting spot` counts as seating."""
    if key == "seating":
        return poi.seating
    return poi.attributes.get(key) is True
