"""What every robot backend shares beyond `RobotBackend`: its error and optional capabilities."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from sasctl.env import Poi
from sasctl.errors import SasctlError


class RobotError(SasctlError):
    """The robot cannot be reached or refused a request; the message names endpoint and fix."""


@runtime_checkable
class ObjectSource(Protocol):
    """A backend that reports dynamic detections (YOLO) to merge into the manifest."""

    def detections(self) -> tuple[Poi, ...]: ...


@runtime_checkable
class Cancellable(Protocol):
    """A backend that can stop a goal in flight (Ctrl-C twice)."""

    def cancel(self) -> None: ...
