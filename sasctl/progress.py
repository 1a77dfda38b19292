"""Progress bars on stderr for work that can take more than a second (reading many logs,
replaying many decisions).

Off unless the CLI turns it on (`enable`), which it does only when stderr is a terminal and
neither `--quiet` nor `--format json` was given; off, `track` is the bare iterable and rich is
never imported. Library loops call `track` instead of taking a callback each.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Sized
from typing import Any, TypeVar

T = TypeVar("T")
_ENABLED: list[bool] = [False]


def enable(on: bool) -> None:
    """Turn progress bars on or off for this process."""
    _ENABLED[0] = on


def enabled() -> bool:
    """Whether progress bars are on."""
    return _ENABLED[0]


def track(
    items: Iterable[T],
    what: str,
    unit: str = "files",
    records: Callable[[T], int] | None = None,
    total: int | None = None,
) -> Iterator[T]:
    """Yield `items`, advancing a bar `what` (and a records/s counter when `records` is given).

    `records(item)` is asked after the item has been processed by the loop body.
    """
    if not _ENABLED[0]:
        yield from items
        return
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
    )

    from sasctl.render import console

    if total is None and isinstance(items, Sized):
        total = len(items)
    columns: list[Any] = [
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn(unit),
        TextColumn("{task.fields[rate]}"),
        TimeElapsedColumn(),
    ]
    with Progress(*columns, console=console(stderr=True), transient=True) as bar:
        task = bar.add_task(what, total=total, rate="")
        n = 0
        for item in items:
            yield item
            if records is not None:
                n += records(item)
            elapsed = bar.tasks[0].elapsed or 0.0
            rate = f"· {n:,} records, {n / elapsed:,.0f}/s" if records and elapsed else ""
            bar.update(task, advance=1, rate=rate)
