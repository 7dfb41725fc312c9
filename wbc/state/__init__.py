"""The tick's State: what tasks read, computed once per tick with pinocchio."""

from .state import FrameState, State

__all__ = ["FrameState", "State"]
