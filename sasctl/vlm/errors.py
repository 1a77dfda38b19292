"""The VLM subsystem's error: an endpoint that cannot be used, said in one line with the fix."""

from __future__ import annotations

from sasctl.errors import SasctlError, Unavailable


class VlmError(SasctlError):
    """An unreachable server, a model that is not pulled, a timeout, an unusable replay file."""


class VlmUnavailable(VlmError, Unavailable):
    """The server cannot be reached, does not answer in time, or lacks the model (exit 3)."""
