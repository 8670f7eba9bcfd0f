"""Live plots: acquisition (streams or polling), ring buffers, analysis, and the Plots dock.

Everything but ``plot_panel`` is free of Qt: ``planner`` (shared with the watch list),
``channels``, ``buffers``, ``acquisition``, ``analysis`` and ``plot_model`` run and are tested
without a display.
"""
