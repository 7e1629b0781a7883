"""The plugin's host parameters, named once: what the DSP (:mod:`singingbowl.synth.plugin.dsp`), the
generated C++ header (:mod:`singingbowl.synth.plugin.builder`) and the documentation read. No compiled code here,
so that reading the table costs nothing."""

from singingbowl.microphones import PAIRS, REFERENCE
from singingbowl.params import BY_ID

from ..room import ROOM_KINDS

#: the host parameters: id, name, unit, minimum, maximum, default, what it does. Ranges and units of
#: force, speed, angle and gain are those of :data:`singingbowl.params.PARAMETERS`, the microphones' those
#: of ``render --mic``; force and speed have 0 for "each bowl's own" (its [play] table), as the MIDI map's
#: rub_force_n and rub_speed_m_per_s. The lists (:data:`CHOICES`) have None for their maximum (their
#: length); the reference pitch's default (None) is the baked map's tuning_a4_hz.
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
    ("mic", "Microphones", "", 0.0, None, float(tuple(PAIRS).index(REFERENCE.kind)),
     "the stereo pair (render --mic): XY (coincident), ORTF, NOS or AB (spaced omnis)"),
    ("mic_distance", "Mic distance", "m", 0.05, 100.0, REFERENCE.distance_m,
     "horizontal distance of the pair from the bowl's axis (render --mic-distance)"),
    ("mic_height", "Mic height", "m", -5.0, 50.0, REFERENCE.height_m,
     "height of the pair above the rim (render --mic-height)"),
    ("mic_azimuth", "Mic azimuth", "deg", -180.0, 180.0, REFERENCE.azimuth_deg,
     "where round the bowl the pair stands, in the bowl's frame (render --mic-azimuth)"),
    ("reference_pitch", "Reference pitch", "Hz", 400.0, 480.0, None,
     "where A4 sounds: the next notes transposed by 12 log2(reference / A4 of the tuning), each key keeping its "
     "bowl (render --midi --reference-pitch)"),
    ("room", "Room", "", 0.0, None, 0.0,
     "the room around the bowl (render --room): off, small (RT60 0.6 s) or hall (2.2 s); a change while it "
     "sounds fades the old room out and the new one in"),
    ("room_level", "Room level", "dB", -60.0, 12.0, 0.0,
     "the room's level re its own (small: 0.25, hall: 0.35 of the dry sound; render --room-level-db)"),
)
(PARAM_BOWL, PARAM_PUJA, PARAM_SPLIT, PARAM_FORCE, PARAM_SPEED, PARAM_SIDE, PARAM_ANGLE, PARAM_GAIN,
 PARAM_MIC, PARAM_MIC_DISTANCE, PARAM_MIC_HEIGHT, PARAM_MIC_AZIMUTH, PARAM_REFERENCE, PARAM_ROOM,
 PARAM_ROOM_LEVEL) = range(15)
#: the kinds of microphone pair, in the order of the Microphones list (:data:`singingbowl.microphones.PAIRS`)
MIC_KINDS = tuple(PAIRS)
#: the list parameters: id, their values (from the bank the plugin bakes,
#: :class:`singingbowl.synth.midi.MidiBank`, or fixed)
CHOICES = {"bowl": lambda bank: bank.choices, "puja": lambda bank: bank.pujas, "mic": lambda bank: MIC_KINDS,
           "room": lambda bank: ROOM_KINDS}
#: what each value of a list parameter is called in a host
CHOICE_LABELS = {"bowl": lambda name: "Keyboard bank" if name == "bank" else name,
                 "puja": lambda name: name or "Each bowl's own",
                 "mic": lambda name: name.upper(),
                 "room": lambda name: "Off" if name == "none" else name.capitalize()}
#: the toggles (shown as on/off)
TOGGLES = {"side"}
#: the integers (stepped)
INTEGERS = {"bowl", "puja", "split_velocity", "side", "mic", "room"}
#: the parameters a control moves on a log scale (the window's sliders): values spanning decades
LOG_TAPER = {"mic_distance"}
#: what a toggle's two values are called in the plugin's window (off, on)
TOGGLE_LABELS = {"side": ("Outside", "Inside")}
#: what a value of 0 means where it is not a number (the window shows these words)
ZERO_LABELS = {"force": "each bowl's own", "speed": "each bowl's own"}
#: the controls a player reaches for: the plugin's window shows them first, larger (the rest below)
PLAYER_CONTROLS = {"bowl", "puja", "force", "speed", "side", "contact_angle", "mic", "room", "gain"}


def plugin_parameters(bank) -> list:
    """:data:`PLUGIN_PARAMETERS` for a plugin baked with ``bank`` (:class:`singingbowl.synth.midi.MidiBank`):
    ``[(id, name, unit, minimum, maximum, default, what, labels)]``, the lists' maximum their last index and
    their labels (else ``[]``), the reference pitch's default the map's (its reference pitch, else the
    tuning's A4)."""
    rows = []
    for pid, name, unit, lo, hi, default, what in PLUGIN_PARAMETERS:
        labels = [CHOICE_LABELS[pid](x) for x in CHOICES[pid](bank)] if pid in CHOICES else []
        if labels:
            hi = float(len(labels) - 1)
        if pid == "reference_pitch":
            default = bank.map.reference_pitch_hz or bank.map.tuning_a4_hz
        rows.append((pid, name, unit, lo, hi, default, what, labels))
    return rows
