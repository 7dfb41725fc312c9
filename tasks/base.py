"""The interface every task implements: :class:`wbc.control.task.Task`, declared beside the
controller that reads its hooks (so that the control layer need not import the task library)."""

from wbc.control.task import Task

__all__ = ["Task"]
