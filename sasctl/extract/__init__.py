"""Memory extraction (§5.2): the decision frame becomes M1..M5, one module per category."""

from sasctl.extract.files import MemoryFormat
from sasctl.extract.model import ExtractOptions, Memory
from sasctl.extract.run import ExtractResult, extract_memory, run_extract

__all__ = [
    "ExtractOptions",
    "ExtractResult",
    "Memory",
    "MemoryFormat",
    "extract_memory",
    "run_extract",
]
