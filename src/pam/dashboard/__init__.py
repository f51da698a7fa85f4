"""The rerun dashboard: the camera feed, the memory graph, decisions, tasks and the arm.

``pam.dashboard.logger.DashboardLogger`` turns bus messages into rerun entities (no Zenoh,
testable in-process); ``pam.dashboard.dashboard.Dashboard`` subscribes to the bus and
follows the memory service, logging through one worker thread (rerun's time cursor is per
thread); ``pam.dashboard.blueprint.blueprint()`` lays out the panels. ``pam dashboard``
runs it.

Nothing is imported here: every ``pam`` command imports this package to register
``pam dashboard``, and rerun (with the pandas it pulls in) takes about 1.5 s to import.
"""
