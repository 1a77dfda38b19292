"""The semantic cascade's word lists: what a word says about where to go (requests, landmarks,
origins, qualifiers, possessives, directions, aversion), and which language a text is in.

Data and pure text tests only; `step` and the guards read them. Words are normalised
(`sasctl.text.normalize`): lower case, no diacritics, no punctuation.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Sequence

from sasctl.resolve.labels import PROXIMITY
from sasctl.text import STOPWORDS, normalize

# Aversion without a negation marker: an embedding scores "the last place I want to be is the
# restroom" as a request for the restroom.
AVERSION = (
    "hate", "hates", "dislike", "detest", "last place", "least", "sick of", "fed up with",
    "urasc", "detest", "ultimul loc", "nu suport",
)  # fmt: skip
# Words that state a need without saying which: "I need a" is not a second request.
NEEDS = frozenset(
    "need want would like looking look find get some somewhere place just where is are there "
    "im vreau as vrea am nevoie unde sunt caut gasesc how do does which what".split()
)
# Romanian puts the qualifier after the noun ("laboratorul de chimie"); these introduce a
# location instead ("laboratorul de langa toalete") and are not qualifiers.
RO_PREPOSITIONS = frozenset("langa la de din dupa intre sub peste fara pentru spre".split())
# Words before a class noun that are not qualifiers of it (determiners, verbs, adverbs).
NOT_QUALIFIERS = (
    STOPWORDS
    | NEEDS
    | RO_PREPOSITIONS
    | frozenset(
        "niste toate toti acel acea acest aceasta sunt vad ud vezi any every other another "
        "him her them us me it both all two three ambele doua".split()
    )
)
# Words before a place's name that make it where someone comes from or a landmark, not where to
# go: "the people leaving CB204", "a colleague from CB204", "the room near the hall entry".
LANDMARK = frozenset(
    "from leaving near beside behind opposite past outside by din langa dupa aproape "
    "iese ies iesi parasesc".split()
)
# People a place is said of: "the lab tech in CB204 asked me to fetch the extinguisher", "my
# colleagues at CB203": the place is whose they are, not where to go (an origin, as "from").
# "someone sitting on the radiator": a place said of where a person is (an origin, as "the
# tech in CB204"), by a posture verb and a preposition after the person.
POSTURES = frozenset("sitting standing waiting leaning sleeping resting sat stood".split())
POSTURE_AT = frozenset("on at by in near beside".split())
PERSONS = frozenset(
    "tech technician friend friends colleague colleagues professor professors teacher teachers "
    "student students people guy guys girl man woman lady cleaner cleaners staff assistant "
    "secretary boss supervisor someone somebody everyone group class team classmates "
    "laborant laborantul laboranta prieten prietenul prietena prietenii coleg colegul colega "
    "colegii colegele profesor profesorul profesoara studentii studentul oamenii cineva".split()
)
PERSON_PLACE = frozenset("in of din de".split())  # not "at": "meet my group at the entrance"
# Words after which "near X" is where to go: "take me near", "vreau lângă", "wait by".
GO_TO = frozenset("me us go get stay wait sit want vreau ma mergi merg stau sta".split())
# Words placing a goal by a place (a subset of the landmark words: not "from", "leaving").
NEAR = frozenset("near beside by langa aproape".split())
NEAR_PAIRS = frozenset({("next", "to"), ("close", "to"), ("aproape", "de")})
# Landmark words that make a place where someone comes from: the goal is not placed by it.
ORIGIN = frozenset("from leaving din iese ies iesi parasesc".split()) | {"out of", "de la"}
# Where something is, not what it is: "the plants along the south window".
ALONG = frozenset("along by at beneath under above".split())
# Pronouns by which the rest of an instruction is about the place it names.
THEM = frozenset("them it they those ele ei le".split())
# Heat and cold: the model places "it is very cold in the hallway" near "it is hot in this
# corridor", and "somewhere I can cool down" near "warm up" (antonyms share contexts), so a
# match whose phrase is at the other pole is refused. A pole is a state and its remedy.
HOT = frozenset(
    "hot boiling sweating sweat overheating sweltering stuffy oven sauna roasting baking "
    "melting fierbinte transpirat "
    "cool cooler cooling racoresc racori racoreasca".split()
)
COLD = frozenset(
    "cold freezing frozen chilly icy ice shivering shiver chattering chatter brr numb frig rece "
    "inghetat inghetata "
    "warm warmer warmth incalzesc incalzi incalzeasca".split()
)
# "too warm" is a state of heat, not the warmth a cold person asks for.
_TOO = re.compile(r"\b(?:too|so|very|prea|foarte) (?:warm|cald)\b")


def _temperature_words(text: str) -> set[str]:
    return set(_TOO.sub("hot", normalize(text)).split())


def says_temperature(text: str) -> bool:
    """Whether a text speaks of heat or cold (then `polarity_clash` is worth asking)."""
    words = _temperature_words(text)
    return not (HOT.isdisjoint(words) and COLD.isdisjoint(words))


def polarity_clash(text: str, phrase: str) -> bool:
    """Whether `text` is at one pole (hot, or wanting to cool down) and `phrase` only at the
    other (cold, or wanting warmth)."""
    said, matched = _temperature_words(text), _temperature_words(phrase)
    for one, other in ((HOT, COLD), (COLD, HOT)):
        if (
            not one.isdisjoint(said)
            and other.isdisjoint(said)
            and one.isdisjoint(matched)
            and not other.isdisjoint(matched)
        ):
            return True
    return False


# "another lab", "a different toilet", "alt laborator": not the one named.
OTHER = frozenset("another other different else alt alta altul alte celalalt cealalta".split())
# Words pointing back to something named elsewhere in the instruction.
BACK = frozenset("one ones those them it that these cel cea cei cele".split())
LANDMARK_PAIRS = frozenset({("next", "to"), ("out", "of"), ("de", "la"), ("in", "front")})
# The model (all-MiniLM-L6-v2) was trained on English; on Romanian it matches subwords, not
# meaning ("unde e cald?", where is it warm, scores as "e prea cald", it is too warm). Measured
# on the dev half it is not precise enough, so Romanian stays on the lexicon path (Steps 0-6) and
# escalates what those cannot answer. `SemanticStep.languages` widens it (the benchmark does).
MODEL_LANGUAGES = frozenset({"en"})
# Languages glossed into English (`glossary.py`) before the step, instead of staying on Steps 0-6.
GLOSSED_LANGUAGES = frozenset({"ro"})
# Romanian words that are not English ones, and Romanian letters: enough to tell the two apart
# on the evaluation set (272 of 272 instructions).
RO_WORDS = frozenset(
    "la du de si sa ma mi pe cu din un unde vreau sunt nevoie aici e este spre catre care ce nu "
    "sau mai ii imi iti ne vino hai".split()
)
RO_LETTERS = re.compile("[ăâîșşțţĂÂÎȘŞȚŢ]")
# Possessives before (EN) or after (RO) a class noun: "my lab", "laboratorul meu" is one lab
# the map cannot tell from the others, so neither the nearest nor a guess will do.
POSSESSIVE_BEFORE = frozenset("my our his her their your".split())
POSSESSIVE_AFTER = frozenset("meu mea mei mele nostru noastra tau ta lui ei lor".split())
# A class followed by "with"/"cu" and a word the map never uses is one the map cannot pick:
# "the lab with the glass partition wall".
WITH = frozenset({"with", "cu"})
# "laboratorul de chimie" and its gloss "lab of chemistry": a qualifier after the class.
OF = frozenset({"de", "of"})
# Compass roots and the words that mean them ("nord" is glossed, but a code-mixed one is not).
COMPASS = {
    "north": frozenset({"nord", "nordic"}),
    "south": frozenset({"sud", "sudic"}),
    "east": frozenset({"est", "estic"}),
    "west": frozenset({"vest", "vestic"}),
}
# Words naming a part of a room (which door, which side).
# A part of a room asked by its role ("the exit of CB203", "pe unde se iese din sala CB203"):
# the part whose obj_id carries the role word is that part, whichever is nearer the robot.
# A room's back door is the side one leaves by, its main or front door the way in (how people
# name a room's two doors when they do not say "exit" or "entrance").
PART_ROLES = {
    "exit": frozenset("exit exits back rear iese ies iesi iesire iesirea spate".split()),
    "entrance": frozenset(
        "entrance enter entry main front intrare intrarea intra intru principala".split()
    ),
}
PART_WORDS = frozenset(
    "door doors entrance entry exit side back front main rear way "
    "usa usi intrare intrarea iesire iesirea spate fata principala".split()
)
PROXIMITY_WORDS = frozenset(w for k in PROXIMITY for w in k.split())
# Words placing one instance of a class apart from the others (where it is, which part): the
# nearest instance would ignore them.
WHERE = frozenset(
    "north south east west northern southern eastern western northeast northwest southeast "
    "southwest end far middle corner back rear front main left right top bottom "
    "furthest farthest easternmost westernmost northernmost southernmost".split()
)
# Compass words qualify a place by where it is, which the map says in English.
DIRECTIONS = frozenset("nord sud est vest estic vestic nordic sudic".split())
# A token with a digit names a room, floor or code ("cb205", "101", "a1").
CODE = re.compile(r"\d")
# ... unless it counts or tells the time: "since 7 am", "for 10 minutes", "the 3d printer"
# ("2nd floor" stays a code: a floor the map may not have).
_UNITS = frozenset(
    "am pm h hr hrs hour hours min mins minute minutes sec seconds day days week weeks "
    "times people persons euro euros lei percent oclock o ore zile ani years".split()
)
_COUNT = re.compile(r"^\d+(?P<unit>d|am|pm|h|min)?$")


def room_codes(words: Sequence[str]) -> list[str]:
    """The words that may name a room, floor or code: a digit, not counting or telling time."""
    out = []
    for k, w in enumerate(words):
        if not CODE.search(w):
            continue
        count = _COUNT.match(w)
        after = words[k + 1] if k + 1 < len(words) else ""
        if count is not None and (count.group("unit") or after in _UNITS):
            continue
        out.append(w)
    return out


# Where the speaker already is, which says nothing of what they want: "is there a way out on
# this floor?" (the model read "floor" as `not_here`'s "another floor").
SCOPE = re.compile(
    r"\b(?:on|in|at) (?:this|the same) (?:floor|level|building|corridor|hallway)\b"
    r"|\b(?:pe|la) (?:acest|etajul) (?:etaj|asta|acesta)\b"
)
# Commands to the robot itself, not requests for a place: "stop", "come here", "wait here"
# (the model scored "come here" as the exit, "wait here" as a seat).
CONTROL = re.compile(
    r"^(?:please |hey |robot |just |ok |okay |now |then )*"
    r"(?:stop|halt|pause|freeze|wait|stay|come|come here|come back|"
    r"wait here|stay here|wait for me|follow me|go back|back up|turn (?:left|right|around)|"
    r"go (?:left|right|straight|forward|faster|slower)|move|move (?:forward|back|on)|"
    r"slow down|hurry|hurry up|faster|slower|stai|opreste|opreste te|vino|vino aici|"
    r"asteapta|asteapta aici|urmeaza ma|mergi inapoi)(?: please| now| here| te rog)*$"
)
# How a request starts says nothing about where: "take me to the gents" is about "the gents".
REQUEST = re.compile(
    r"^(?:(?:please|pls|hey|robot|can|could|would|will|you|take|bring|guide|lead|walk|drive|"
    r"get|go|head|me|us|to|towards|toward|find|show|the|du|ma|duceti|condu|conduceti|mergi|"
    r"merge|hai|te|rog|la|spre|catre|pana)\s+)+"
)

REQUEST_WORDS = frozenset(
    "please pls hey robot can could would will you take bring guide lead walk drive get go head "
    "me us to towards toward find show the du ma duceti condu conduceti mergi merge hai te rog "
    "la spre catre pana s lab laboratory laboratorul".split()
)


def language(text: str) -> str:
    """ "ro" for Romanian (its letters or words), else "en"."""
    if RO_LETTERS.search(text) or not RO_WORDS.isdisjoint(normalize(text).split()):
        return "ro"
    return "en"


def after_landmark(words: Sequence[str], k: int) -> bool:
    """Whether the word at `k` follows a landmark preposition, with at most one modifier
    between ("along the south window", "next to the plants"), or a possessive ("next to the
    men's toilet": "men s")."""
    before = [w for w in words[:k] if w not in ("the", "a", "an")]
    if len(before) >= 2 and before[-1] == "s":
        before = before[:-2]  # "men s": one modifier
    before = before[-3:]
    if any(w in LANDMARK or w in ALONG for w in before[-2:]):
        return True
    pairs = itertools.pairwise(before)
    return any(p in LANDMARK_PAIRS for p in pairs)


def goes_near(before: Sequence[str], word: str) -> bool:
    """Whether "near X" is where to go ("take me near the radiator", "vreau lângă calorifer",
    "wait by the window"): a proximity word right after the request, with no place noun
    between, makes X the destination, not a landmark."""
    return (word in NEAR or word in ("next", "close")) and bool(before) and before[-1] in GO_TO


def aversion(norm: str) -> str | None:
    padded = f" {norm} "
    return next((c for c in AVERSION if f" {c} " in padded), None)
