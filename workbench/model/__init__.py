"""Qt-free state of the workbench window: the connection, log buffer, watch list, sessions.

``connection.Connection`` is the one way to a target (its link thread, session, plots'
acquisition and commands; every call into a target is in ``target_calls``); ``records``
re-exports the bridge's enums and records the windows show. Everything here imports no Qt, so
it runs and is tested without a display (tests/model); ``workbench.gui`` binds these objects
to widgets and carries their events across threads as Qt signals.
"""
