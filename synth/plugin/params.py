"""The plugin's host parameters, named once: what the DSP (:mod:`singingbowl.synth.plugin.dsp`), the
generated C++ header (:mod:`singingbowl.synth.plugin.builder`) and the documentation read. No compiled code here,
so that reading the table costs nothing."""

from singingbowl.params import BY_ID

#: the host parameters: id, name, unit, minimum, maximum, default, what it does. Ranges and units of
#: force, speed, angle, gain and listeners are those of :data:`singingbowl.params.PARAMETERS`; force and
#: speed have 0 for "each bowl's own" (its [play] table), as the MIDI map's rub_force_n and rub_speed_m_per_s.
#: The bowl and the puja are lists (:data:`CHOICES`): their maximum (None here) is the baked bank's.
PLUGIN_PARAMETERS = (
    ("bowl", "Bowl", "", 0.0, None, 0.0, "the keyboard bank (each key the bank bowl nearest it), or one bank bowl "
     "on every key within 24 semitones of its pitch, transposed to it (as the map's bowl and program change)"),
    ("puja", "Puja", "", 0.0, None, 0.0, "the puja that rubs: each bowl's own, or one for every bowl (the map's "
     "puja)"),
    ("split_velocity", "Strike from velocity", "", 1.0, 127.0, 64.0,
     "notes at this velocity or louder strike, softer ones rub (the map's split_velocity; 1: every note strikes)"),
    ("force", "Force", "N", 0.0, 20.0, 0.0, "normal force of the rubbing voices (0: each bowl's own)"),
    ("speed", "Speed", "m/s", 0.0, 2.0, 0.0, "rubbing speed round the rim (0: each bowl's own)"),
    ("side", "Side", "", 0.0, 1.0, 0.0, "0: rub outside (it sings), 1: inside (it does not)"),
    ("contact_angle", "Contact angle", "deg", -180.0, 180.0, 9.0, "where the next notes strike and start to rub"),
    ("gain", "Gain", "dB", -80.0, 24.0, BY_ID["gain"].default,
     "the instrument's gain, full scale per m/s of rim velocity (as play --gain-db and render --midi --gain-db)"),
    ("listener_left", "Left listener", "deg", -180.0, 180.0, BY_ID["listener_left"].default,
     "azimuth the left channel hears the bowl from"),
    ("listener_right", "Right listener", "deg", -180.0, 180.0, BY_ID["listener_right"].default,
     "azimuth the right channel hears the bowl from"),
)
(PARAM_BOWL, PARAM_PUJA, PARAM_SPLIT, PARAM_FORCE, PARAM_SPEED, PARAM_SIDE, PARAM_ANGLE, PARAM_GAIN,
 PARAM_LISTENER_L, PARAM_LISTENER_R) = range(10)
#: the list parameters: id, the bank's attribute that names their values
#: (:class:`singingbowl.synth.midi.MidiBank`)
CHOICES = {"bowl": "choices", "puja": "pujas"}
#: what each value of a list parameter is called in a host, from the bank's names
CHOICE_LABELS = {"bowl": lambda name: "Keyboard bank" if name == "bank" else name,
                 "puja": lambda name: name or "Each bowl's own"}
#: the toggles (shown as on/off)
TOGGLES = {"side"}
#: the integers (stepped)
INTEGERS = {"bowl", "puja", "split_velocity", "side"}
