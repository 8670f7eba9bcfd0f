"""The Plots dock's widgets (pyqtgraph): stacked and XY plots, curves, the curve dialog.

The state and analysis they show are headless (``workbench.plots``); the samples come from
``workbench.acquire``.
"""
