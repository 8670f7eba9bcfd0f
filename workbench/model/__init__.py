"""Qt-free state of the workbench window: link worker, log buffer, watch list, session files.

Everything here imports no Qt, so it runs and is tested without a display; ``workbench.gui``
binds these objects to widgets and carries their events across threads as Qt signals.
"""
