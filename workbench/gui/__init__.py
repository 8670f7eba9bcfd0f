"""The workbench's desktop window (PySide6): docks over the Qt-free models of ``workbench.model``.

Everything that is logic (the link worker with reconnect, the watch list, the log buffer, the
session files) lives in ``workbench.model`` and imports no Qt; the modules here only show that
state in widgets and carry events from the worker thread to the GUI thread as queued signals.
"""
