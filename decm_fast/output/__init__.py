"""What a run gives back: the result and its tables, ParaView files and figures."""

from .dynamic import DynamicResult
from .result import Result

__all__ = ["DynamicResult", "Result"]
