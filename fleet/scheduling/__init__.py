"""Fleet scheduling: a shared stream of tasks, the board that keeps it (:mod:`.board`), and the
dispatchers that assign its tasks to robots (:mod:`.dispatchers`); ``docs/scheduling.md``."""

from fleet.scheduling.board import TaskBoard
from fleet.scheduling.dispatchers import (
    DISPATCHERS,
    Candidate,
    Dispatcher,
    Order,
    dispatcher_names,
    register_dispatcher,
)
from fleet.scheduling.task import Task

__all__ = [
    "DISPATCHERS",
    "Candidate",
    "Dispatcher",
    "Order",
    "Task",
    "TaskBoard",
    "dispatcher_names",
    "register_dispatcher",
]
