"""PID gain tuning, without Qt: controllers found in the parameter registry, gain editing with
links and undo, named gain sets, experiments (pushes on the simulated robot, steps and pulses on
any target) with response metrics, and an auto-tuner that searches the gains with
``scipy.optimize`` on the simulated robot over a documented cost, reporting a held-out cost.
See ``docs/tuning.md`` for the naming convention firmware authors follow and for the cost.
"""
