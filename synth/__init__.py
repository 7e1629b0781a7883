"""The instrument (installed as ``singingbowl.synth``): voices of the physical model played by control events.

The modules in this folder are the instrument itself, with no audio, MIDI, network or file output:

- ``events`` and ``control`` turn what a player sets (the parameters of :mod:`singingbowl.params`) into
  typed events; ``commands`` and ``sync`` are the codes and fences through which events reach the
  audio block; ``arrays`` and ``table`` name every array of the block; ``block`` is the compiled audio block
  (commands, smoothing, voices, mix) and ``callback`` its one compiled entry; ``pool`` holds the voices and
  their preset loads; ``processor`` is the one instrument (``prepare``/``process``/``reset``/state);
  ``midi``, ``midimap`` and ``tuning`` are the compiled MIDI map and what it reads (the bank, scales);
  ``ratelog`` rate-limits the log of the live path; ``room`` is the compiled room (early reflections and a
  delay-network tail) that ``render --room`` and the plugin add to the output.

Its edges, one subpackage a job, each building on the modules above (never on each other, except ``cli``):

- :mod:`singingbowl.synth.live`: real-time play (the PortAudio stream, JACK, MIDI ports, OSC, the browser
  panel, session management);
- :mod:`singingbowl.synth.offline`: renders to files (WAV/FLAC writing, scores, MIDI files, endings, the room's streaming);
- :mod:`singingbowl.synth.plugin`: the LV2/VST3/CLAP plugin built from the same compiled block;
- :mod:`singingbowl.synth.cli`: the ``singingbowl`` command, one module a command, which may use all of them.

The rule is checked by ``tests/test_layout.py``: the instrument imports none of its edges and no I/O library
(sounddevice, soundfile, rtmidi, mido, socket, aiohttp, subprocess).
"""
