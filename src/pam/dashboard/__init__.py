"""The rerun dashboard: the camera feed, the memory graph, decisions, tasks and the arm.

``DashboardLogger`` turns bus messages into rerun entities (no Zenoh, testable in-process);
``Dashboard`` subscribes to the bus and follows the memory service, logging through one
worker thread (rerun's time cursor is per thread). ``pam dashboard`` runs it.
"""

from pam.dashboard.blueprint import blueprint
from pam.dashboard.logger import DashboardLogger

__all__ = ["DashboardLogger", "blueprint"]
