"""Live plots: acquisition (streams or polling), ring buffers, analysis, and the Plots dock.

Everything but ``plot_panel``, ``curve_dialog`` and ``live_curve`` is free of Qt: ``planner``
(shared with the watch list), ``channels``, ``buffers``, ``decimate``, ``follow_range``,
``acquisition``, ``analysis`` and ``plot_model`` run and are tested without a display.
"""
