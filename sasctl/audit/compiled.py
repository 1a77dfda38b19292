"""Importing this compiles every record validator, including each decision method's.

The validate pool's server imports it before forking its workers, so the ~0.5 s of compiling
is paid once, not once per worker. Nothing else imports it: a single process compiles only
the validators its records need.
"""

from __future__ import annotations

from sasctl.audit.schema import warm

warm()
