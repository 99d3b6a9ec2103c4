"""What a run gives back: the result and its tables, ParaView files and figures."""

from .result import Result

__all__ = ["Result"]
