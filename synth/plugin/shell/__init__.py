"""The plugin's C++ shell (DPF), built by ``singingbowl plugin build`` (:mod:`singingbowl.synth.plugin.builder`)."""
