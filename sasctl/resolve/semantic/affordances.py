"""What the map knows, as text: the affordance vocabulary (`classes.yaml`) and the POI documents.

`classes.yaml` lives in the map directory beside the POI GeoJSON (README "Affordances"). It is
data, checked here with one-line errors naming file and field. Every target the semantic step
can answer is a group of nodes with phrases that describe it:

- a class ("restroom": its instances' nodes; the class name and its `classes` phrases),
- an attribute group ("seating": every POI whose `seating` is true; its `attributes` phrases),
- one POI (its node; obj_id words, "<type> <class>", location description, true flags),
- a promoted example of the digest (its node; the example text: semantic Step 0),
- `not_here` (no node): places the building lacks, so "take me to the cafeteria" escalates.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from sasctl.env import Environment, Poi
from sasctl.errors import EnvError, located

FILE_NAME = "classes.yaml"
LANGS = ("en", "ro")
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


EMPTY = Vocabulary({}, {}, (), None, None)


def vocabulary_path(env: Environment) -> Path:
    """`classes.yaml` beside the environment's POI file (or its graph, when it has none)."""
    beside = env.files.pois if env.files.pois is not None else env.files.graph
    return beside.parent / FILE_NAME


def _phrases(path: Path, where: str, entry: Any) -> tuple[str, ...]:
    if isinstance(entry, list):
        entry = {"en": entry}
    if not isinstance(entry, dict):
        raise EnvError(located(path, "expected a mapping of en/ro phrase lists", field=where))
    out: list[str] = []
    for lang, items in entry.items():
        if lang not in LANGS:
            raise EnvError(located(path, f"unknown language {lang!r} (en, ro)", field=where))
        if not isinstance(items, list):
            raise EnvError(located(path, "expected a list of phrases", field=f"{where}.{lang}"))
        for k, item in enumerate(items):
            if not isinstance(item, str) or not item.strip():
                raise EnvError(
                    located(path, f"{item!r} is not a phrase", field=f"{where}.{lang}[{k}]")
                )
            out.append(item.strip())
    return tuple(out)


def _section(path: Path, doc: dict[str, Any], key: str) -> dict[str, tuple[str, ...]]:
    raw = doc.get(key) or {}
    if not isinstance(raw, dict):
        raise EnvError(located(path, "expected a mapping", field=key))
    return {str(name): _phrases(path, f"{key}.{name}", v) for name, v in raw.items()}


def load_vocabulary(path: Path) -> Vocabulary:
    """Parse a `classes.yaml` (absent: an empty vocabulary). A class no POI has is unused: one
    file may serve several POI files (FIIR's `fire hydrant` is `fire extinguisher` in v2)."""
    try:
        blob = path.read_bytes()
    except FileNotFoundError:
        return EMPTY
    try:
        doc = yaml.safe_load(blob) or {}
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = None if mark is None else mark.line + 1
        raise EnvError(located(path, f"not valid YAML ({exc})", line=line)) from None
    if not isinstance(doc, dict):
        raise EnvError(located(path, "expected a mapping with classes/attributes/not_here"))
    unknown = sorted(set(doc) - {"classes", "attributes", "not_here"})
    if unknown:
        raise EnvError(
            located(path, "unknown section (classes, attributes, not_here)", field=unknown[0])
        )
    classes = _section(path, doc, "classes")
    not_here = _phrases(path, "not_here", doc.get("not_here") or {})
    md5 = hashlib.md5(blob).hexdigest()
    return Vocabulary(classes, _section(path, doc, "attributes"), not_here, md5, path)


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
