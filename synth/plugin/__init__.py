"""The plugin: the instrument's compiled block as LV2, VST3 and CLAP plugins (``singingbowl plugin build``).

Owns the host parameters (``params``), the compiled entry points (``dsp``), the build (``builder``: the DSP
object, the generated header and data, DPF's make) and the C++ shell (``shell/``). It may import the
instrument (:mod:`singingbowl.synth`) and the physics (:mod:`singingbowl`), never
:mod:`~singingbowl.synth.live`, :mod:`~singingbowl.synth.offline` or :mod:`~singingbowl.synth.cli`.
"""
