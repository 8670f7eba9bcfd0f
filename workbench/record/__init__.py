"""Recordings: live samples, the firmware's log, events and commands saved as MCAP, read back.

Headless, between the acquisition and the connection: ``writer`` writes a recording as it
comes (``RecordingWriter``), ``tap`` feeds it from a live ``Acquisition`` and the target's log,
``metadata`` gathers the file's facts (firmware, ELF, link, parameters), ``schema`` says what
each channel holds, and ``reader`` opens a recording offline (``open_recording``).
"""

from .reader import NotARecording, Recording, open_recording
from .schema import Variable
from .writer import RecordingError, RecordingWriter

__all__ = ["NotARecording", "Recording", "RecordingError", "RecordingWriter", "Variable",
           "open_recording"]
