"""The console script (`sasctl`) and `python -m sasctl`: the CLI imported with the cyclic
collector paused.

Importing typer and the CLI builds some 100,000 objects, none of them garbage, and every
burst of allocations would have the collector walk all of them again (about 4 ms of a 100 ms
`sasctl resolve`). `gc.freeze()` then sets them aside, so the command's own collections skip
them too. In-process callers import `sasctl.cli` themselves and keep their collector as it is.
"""

from __future__ import annotations

import gc


def entry() -> None:
    """Import the CLI with collection paused, then run it (`cli.entry`) in this process."""
    was = gc.isenabled()
    gc.disable()
    try:
        from sasctl.cli import entry as run
    finally:
        gc.freeze()
        if was:
            gc.enable()
    run()
