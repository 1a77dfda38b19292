"""`resolution_method`, the one enum the resolver shares with the decision record.

Its own module so that `sasctl resolve` loads it without the record's fields, outcomes and
draft (`audit/record.py` re-exports everything here).
"""

from __future__ import annotations

from enum import StrEnum


class Method(StrEnum):
    """`resolution_method` as the logs spell it (and the resolver's own `escalate`)."""

    M3_PREFERENCE = "L3a_m3_preference"  # Step 0: a promoted M3 preference
    DETERMINISTIC = "L3a_deterministic"  # Steps 1-6
    SEMANTIC = "L3a_semantic"  # the semantic step after Steps 0-6 (schema 2.2)
    L3B_VLM = "L3b_vlm"  # L3b proposed the node
    ESCALATED = "escalated"  # escalated, and no L3b answer was acted on (2.1 logs)
    NEGATION_BLOCKED = "L3b_vlm_negation_blocked"  # a negated instruction: never acted on
    ESCALATE = "escalate"  # the resolver's answer "L3a cannot decide"; never logged


# Algorithm 1's own answers; the semantic step's (2.2) are fast-path answers too, but Algorithm 1
# alone cannot reproduce them (replay says so), hence the two sets.
L3A_METHODS = frozenset({Method.M3_PREFERENCE, Method.DETERMINISTIC})
FAST_PATH_METHODS = L3A_METHODS | {Method.SEMANTIC}
ESCALATED_METHODS = frozenset({Method.L3B_VLM, Method.ESCALATED, Method.NEGATION_BLOCKED})
LOGGED_METHODS = FAST_PATH_METHODS | ESCALATED_METHODS
