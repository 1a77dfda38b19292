"""`sasctl refresh` (§5.6): validate -> back up -> extract -> compile -> swap -> diff -> ledger."""

from sasctl.refresh.run import RefreshResult, refresh

__all__ = ["RefreshResult", "refresh"]
