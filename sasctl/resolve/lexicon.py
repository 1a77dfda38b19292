"""Everyday English and Romanian words for the corridor's object classes.

Used only to name the places a negated phrase excludes ("nu mă duce la toaletă" excludes the
restrooms). It never resolves an instruction: Algorithm 1 matches labels lexically, and any
broader mapping from words to places is L3b's job (§4.2 Step 4).
"""

from __future__ import annotations

from sasctl.resolve.labels import Labels, PhraseIndex, phrase

# class name (as in the POI GeoJSON) -> words that name it (normalised: no diacritics).
CLASS_SYNONYMS: dict[str, tuple[str, ...]] = {
    "restroom": (
        "restrooms", "toilet", "toilets", "washroom", "washrooms", "bathroom", "bathrooms",
        "lavatory", "loo", "wc", "toaleta", "toalete", "toaletei", "toaletele",
        "baie", "baia", "baii", "grup sanitar", "grupul sanitar",
    ),
    "potted plant": (
        "plants", "flower", "flowers", "planta", "plante", "plantei", "plantele", "floare",
        "flori", "florile", "ghiveci", "ghiveciul",
    ),
    "radiator": ("radiators", "heater", "calorifer", "caloriferul", "caloriferului", "radiatorul"),
    "laboratory": (
        "lab", "labs", "laboratories", "laborator", "laboratorul", "laboratorului",
        "laboratoare", "sala de laborator",
    ),
    "window": ("windows", "fereastra", "ferestre", "ferestrei", "geam", "geamul"),
    "chair": ("chairs", "seat", "scaun", "scaunul", "scaune", "scaunului"),
    "emergency_exit": ("exit", "exits", "iesire", "iesirea", "iesirii", "iesire de urgenta"),
    "fire hydrant": (
        "hydrant", "extinguisher", "fire extinguisher", "stingator", "stingatorul",
        "extinctor", "extinctorul", "hidrant", "hidrantul",
    ),
    # Session E's map names the same object correctly (AC_EVIDENCE_NOTES.md, section 5).
    "fire extinguisher": (
        "extinguisher", "hydrant", "fire hydrant", "stingator", "stingatorul", "extinctor",
        "extinctorul", "hidrant", "hidrantul",
    ),
}  # fmt: skip


def synonym_index(labels: Labels) -> PhraseIndex[str]:
    """The synonyms of the classes this environment has, as a phrase index onto class names."""
    present = set(labels.instances)
    return PhraseIndex(
        (phrase(word), cls)
        for cls, ws in sorted(CLASS_SYNONYMS.items())
        if cls in present
        for word in ws
    )
