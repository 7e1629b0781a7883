"""The plugin's host parameters, named once: what the DSP (:mod:`singingbowl.synth.plugin.dsp`), the
generated C++ header (:mod:`singingbowl.synth.plugin.builder`) and the documentation read. No compiled code here,
so that reading the table costs nothing."""

from singingbowl.params import BY_ID

#: the host parameters: id, name, unit, minimum, maximum, default, what it does. Ranges and units of
#: force, speed, angle, gain and listeners are those of :data:`singingbowl.params.PARAMETERS`; force and
#: speed have 0 for "each bowl's own" (its [play] table), as the MIDI map's rub_force_n and rub_speed_m_per_s.
PLUGIN_PARAMETERS = (
    ("force", "Force", "N", 0.0, 20.0, 0.0, "normal force of the rubbing voices (0: each bowl's own)"),
    ("speed", "Speed", "m/s", 0.0, 2.0, 0.0, "rubbing speed round the rim (0: each bowl's own)"),
    ("side", "Side", "", 0.0, 1.0, 0.0, "0: rub outside (it sings), 1: inside (it does not)"),
    ("contact_angle", "Contact angle", "deg", -180.0, 180.0, 9.0, "where the next notes strike and start to rub"),
    ("gain", "Gain", "dB", -80.0, 24.0, BY_ID["gain"].default, "the instrument's gain, full scale per m/s of rim velocity (as play --gain-db and render --midi --gain-db)"),
    ("listener_left", "Left listener", "deg", -180.0, 180.0, BY_ID["listener_left"].default,
     "azimuth the left channel hears the bowl from"),
    ("listener_right", "Right listener", "deg", -180.0, 180.0, BY_ID["listener_right"].default,
     "azimuth the right channel hears the bowl from"),
)
PARAM_FORCE, PARAM_SPEED, PARAM_SIDE, PARAM_ANGLE, PARAM_GAIN, PARAM_LISTENER_L, PARAM_LISTENER_R = range(7)
