"""Acquisition, without Qt: from a target's memory to time-stamped samples.

``session`` joins a ``Program`` (the ELF's variables) to a live or offline target and reads and
writes by C access path; ``planner`` packs wanted byte ranges into as few READ_MANY requests or
stream layouts as the target allows; ``channels`` decodes a sample's bytes into numbers;
``buffers`` and ``decimate`` keep fixed-memory ring buffers and draw them at screen
resolution; ``timebase`` is the target's clock (its cycle counter); ``engine`` is the one
stream-or-poll engine, on which ``acquisition`` feeds ring buffers continuously (the plots,
``workbench capture``) and ``recording`` keeps a bounded recording for an experiment. The
plots, the watch list, live experiments and ``workbench capture`` all acquire through here.
"""
