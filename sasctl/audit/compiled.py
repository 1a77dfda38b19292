"""Importing this compiles the fast check's validators (`textcheck`).

The validate pool's server imports it before forking its workers, so compiling is paid once,
not once per worker. The reference validators of `schema.py` (about 0.5 s of compiling) are
compiled where a record first needs them: a clean log never does.
"""

from __future__ import annotations

from sasctl.audit.textcheck import warm

warm()
