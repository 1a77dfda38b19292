"""What every robot backend shares beyond `RobotBackend`: its error and optional capabilities."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from sasctl.env import Poi
from sasctl.errors import SasctlError, Unavailable


class RobotError(SasctlError):
    """The robot refused a request or cannot be used; the message names endpoint and fix."""


class RobotUnavailable(RobotError, Unavailable):
    """The robot does not answer (exit 3)."""


@runtime_checkable
class ObjectSource(Protocol):
    """A backend that reports dynamic detections (YOLO) to merge into the manifest."""

    def detections(self) -> tuple[Poi, ...]: ...


@runtime_checkable
class Cancellable(Protocol):
    """A backend that can stop a goal in flight (Ctrl-C twice)."""

    def cancel(self) -> None: ...
