"""Headless plot logic: what the plots show and how they are analysed, without Qt.

``plot_model`` holds the plots' state (curves, colours, scales, cursors, the session form),
``analysis`` the statistics, trigger search and CSV export, ``follow_range`` the scrolling
window. The widgets that draw them live in ``workbench.gui.plots``; the samples they draw come
from ``workbench.acquire``.
"""
