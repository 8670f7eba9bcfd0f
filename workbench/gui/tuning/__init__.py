"""The Tuning dock's widgets: gain rows, live runs and their overlay, the gain-set compare view.

Everything they show is headless and tested without Qt in ``workbench.tuning``.
"""
