"""Negations that exclude no place: "I can't stand up much longer", "don't forget to take me
to the restroom", "I don't know where the toilet is", "nu mai pot sta în picioare".

The resolver escalates every negation marker it cannot read. Many markers negate the speaker's
state or a verb of finding, not a destination, and the instruction still says what it wants;
people say these far more often than they exclude a place. Two kinds, by the negated verb (the
first word of the marker's scope past fillers such as "really", "mai", "pot"):

- *affirming*: the negated verb still asks for what follows ("forget", "find", "know", "mind",
  "uita", "găsesc", "știu"; "never got to go"): the place after it is wanted, not excluded;
- *state*: the verb says how the speaker or a thing is ("stand", "breathe", "feel", "close";
  "sta", "respira", "simt", "închide"), with no object of its own ("can't stand the heat" has
  one: that is an aversion, and stays a negation) and no place named in its scope.

Either way the whole instruction is resolved as if the marker were not there. Pure word tests:
the resolver checks that a state scope names no place.
"""

from __future__ import annotations

from collections.abc import Sequence

from sasctl.resolve.negation import Marker, Negation

# Negated verbs whose object is still what the speaker wants. ("wait", "care" and "remember"
# are not: "don't wait at the toilet", "I don't care about the restroom", "I don't remember
# asking for the toilet" dismiss the place.)
AFFIRMING = frozenset(
    "forget forgot find locate mind matter uita uitati uitam gasesc gasim gaseste".split()
)
# Verbs of knowing affirm only a question of where or how ("I don't know where the toilet is";
# "I don't know why you want the restroom" asks for nothing).
KNOWING = frozenset("know knows stiu stim".split())
_WHERE = frozenset("where how which unde cum care".split())
# "never got to go to the bathroom", "didn't get to eat": the missed thing is wanted.
_GOT = frozenset("got get gotten managed manage".split())
# Markers of their own that a negation before them turns into a request ("don't forget").
_FORGET = frozenset({"forget", "forget about"})
# Verbs and adjectives of the speaker's (or a thing's) state.
STATE = frozenset(
    "stand standing breathe think feel feeling felt see seen seeing sleep slept focus "
    "concentrate stay last hold cope walk walking move moving close closes closing shut shuts "
    "shutting open opens lock locks "
    "work works working well good great ok okay sure comfortable happy "
    "sta stau respira respir simt simte vad vede rezist inchide deschide merge functioneaza "
    "bine".split()
)
# Words between the marker and its verb that change neither ("can't really stand", "nu mai pot
# sta", "nu mă simt", "nu se închide", "can't keep walking").
_FILLERS = frozenset(
    "really even quite so be been being just very keep keeps mai ma se mi pot poti putem poate "
    "able".split()
)
# An object after a state verb makes it an aversion or an exclusion: "can't stand the heat",
# "don't open the window".
_OBJECT = frozenset(
    "the a an this that these those it them him her his my your our their any".split()
)


# Verbs of perceiving whose object is the speaker's body or the world, not a destination: "I
# can't feel my fingers", "I haven't seen the sky all day", "nu-mi mai simt picioarele". Their
# object is allowed; the resolver still requires the scope to name no place of the map ("I
# can't see the window" names one, and stays an exclusion).
PERCEIVING = frozenset("see seen saw feel felt simt simte vad vazut".split())
# "nu mai pot", "de nu se (mai) poate": "I can't (take it) any more", an intensifier of what is
# said beside it ("mi-e un frig de nu mai pot", "nu mai pot de oboseală"), when nothing but
# "de <state>" or "here" follows.
_CANNOT = frozenset("pot poate".split())
_INTENSIFIED = frozenset("de aici".split())


def _verb_at(scope: Sequence[str]) -> int | None:
    k = 0
    while k < len(scope) and scope[k] in _FILLERS:
        k += 1
    return k if k < len(scope) else None


def kind_of(marker: Marker) -> str | None:
    """ "affirming", "state", or None (the marker may exclude a place)."""
    if marker.postfix or not marker.scope:
        return None
    scope = marker.scope
    k = _verb_at(scope)
    if k is None or (scope[k] in _INTENSIFIED and not _CANNOT.isdisjoint(scope[:k])):
        # Only fillers, or "de ..." after "pot": "nu mai pot (de oboseală)" excludes nothing.
        return "state" if not _CANNOT.isdisjoint(scope[: k if k is not None else None]) else None
    verb = scope[k]
    if marker.text == "never" and verb == "mind":
        return None  # "never mind the extinguisher" dismisses it; "I wouldn't mind" asks
    if verb in AFFIRMING or (verb in _GOT and k + 1 < len(scope) and scope[k + 1] == "to"):
        return "affirming"
    if verb in KNOWING and not _WHERE.isdisjoint(scope[k + 1 : k + 3]):
        return "affirming"
    if verb in STATE and (verb in PERCEIVING or not _has_object(scope[k + 1 : k + 3])):
        return "state"
    return None


def _double(m: Marker, after: Sequence[Marker]) -> bool:
    """ "don't" right before the marker "forget": together, a reminder."""
    return not m.postfix and bool(after) and after[0].start == m.end and after[0].text in _FORGET


def _has_object(after: Sequence[str]) -> bool:
    if not after or after[0] not in _OBJECT:
        return False
    return not (after[0] == "any" and after[1:2] in (["longer"], ["more"], ("longer",), ("more",)))


def excludes_nothing(neg: Negation) -> tuple[Marker, ...] | None:
    """The state markers when every marker of `neg` negates no place (affirming or state);
    None when one may exclude a place (then the negation is read as an exclusion)."""
    states: list[Marker] = []
    found = neg.found
    for k, m in enumerate(found):
        if m.interjection:
            continue
        if _double(m, found[k + 1 : k + 2]) or (k and _double(found[k - 1], (m,))):
            continue  # "don't forget to take me": two markers, one request
        kind = kind_of(m)
        if kind is None:
            return None
        if kind == "state":
            states.append(m)
    return tuple(states)


# "don't use the CB203 exit door, go to its main entrance": the rest is about the negated place
# ("its"), which the rest alone does not name; resolved alone it finds the hall's entrance.
_BACK = frozenset("its their same".split())


def points_back(rest: Sequence[str]) -> bool:
    """Whether what a negation leaves refers to the place it negated."""
    return not _BACK.isdisjoint(rest)
