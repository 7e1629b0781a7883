"""Live play: the instrument on a real-time audio stream, driven from MIDI ports, OSC and the browser panel.

Owns the PortAudio stream (``stream``), the JACK helpers (``jack``: private servers, client names, one libjack),
live MIDI input (``midiin``), OSC (``oscwire`` the bounded parser, ``osc`` the server), the panel of
``play --ui`` (``panel`` and ``panel_static/``) and session management (``nsm``). It may import the instrument
(:mod:`singingbowl.synth`) and the physics (:mod:`singingbowl`), never :mod:`~singingbowl.synth.offline`,
:mod:`~singingbowl.synth.plugin` or :mod:`~singingbowl.synth.cli`.
"""
