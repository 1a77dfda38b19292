"""The VLM subsystem's error: an endpoint that cannot be used, said in one line with the fix."""

from __future__ import annotations

from sasctl.errors import SasctlError


class VlmError(SasctlError):
    """An unreachable server, a model that is not pulled, a timeout, an unusable replay file."""
