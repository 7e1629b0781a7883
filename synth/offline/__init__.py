"""Offline rendering: the instrument rendered to files on a headless machine.

Owns writing WAV/FLAC (``render``: formats, atomic writes, diagnostics), scores (``score``), MIDI files
(``midifile``), how a render ends (``endings``: a natural end, fades) and rooms (``room``). It may import the
instrument (:mod:`singingbowl.synth`) and the physics (:mod:`singingbowl`), never
:mod:`~singingbowl.synth.live`, :mod:`~singingbowl.synth.plugin` or :mod:`~singingbowl.synth.cli`.
"""
