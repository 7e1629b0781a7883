"""MIDI files rendered offline through the compiled MIDI map (mido reads the file; tempo changes at
sample accuracy): ``singingbowl render --midi``. The map itself is :mod:`singingbowl.synth.midi`."""

from __future__ import annotations

from pathlib import Path

from ..midi import MidiMapper
from .render import MAX_SECONDS


class MidiFileError(ValueError):
    """A MIDI file that cannot be read; the message names it."""


def render_midi_file(processor, path, tail_s=4.0, mapping=None, progress=None, total_s=None):
    """Render a MIDI file offline through :class:`MidiMapper`.

    Tempo changes are honoured (mido gives each message's delta in seconds);
    every message acts at its sample ``round(t * sample_rate)``. The render
    lasts to the last message plus ``tail_s`` seconds of ringing, or ``total_s`` seconds
    when given (messages after it are left out).

    Returns
    -------
    np.ndarray [shape=(channels, samples)]
    """
    timed, total = midi_file_messages(processor, path, tail_s, mapping, total_s)
    return processor.render_messages(timed, total, progress)


def midi_file_messages(processor, path, tail_s=4.0, mapping=None, total_s=None):
    """The messages of a MIDI file as timed events for the processor, ``([(sample, event, args)],
    total samples)``: each event feeds the message's bytes to the compiled map at its sample
    (see :func:`render_midi_file`)."""
    import mido

    path = Path(path)
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise MidiFileError(f"{path}: cannot read: {exc.strerror}") from None
    if size == 0:
        raise MidiFileError(f"{path}: the file is empty (expected a standard MIDI file)")
    with open(path, "rb") as fh:
        head = fh.read(4)
    if head != b"MThd":
        raise MidiFileError(f"{path}: not a standard MIDI file (it does not start with 'MThd')")
    try:
        midi = mido.MidiFile(path)
    except EOFError:
        raise MidiFileError(f"{path}: the MIDI file is truncated (it ends inside a track)") from None
    except (OSError, ValueError, KeyError, IndexError) as exc:
        raise MidiFileError(f"{path}: not a readable MIDI file: {exc or type(exc).__name__}") from None
    mapper = MidiMapper(processor, mapping)
    fs = processor.sample_rate
    t = 0.0
    timed = []
    notes = set()  # the notes the file plays (note-ons with a velocity) within what is rendered
    for msg in midi:  # mido yields real-time deltas with tempo changes applied
        t += msg.time
        if msg.is_meta or msg.type == "sysex":
            continue
        raw = msg.bytes()
        if raw[0] & 0xF0 == 0x90 and len(raw) > 2 and raw[2] > 0 and (total_s is None or t < total_s):
            notes.add(raw[1])
        timed.append((int(round(t * fs)), mapper.feed, (raw[0], raw[1] if len(raw) > 1 else 0,
                                                        raw[2] if len(raw) > 2 else 0)))
    if total_s is None and t + tail_s > MAX_SECONDS:
        raise MidiFileError(f"{path}: its last event is at {t:.0f} s; a render is at most {MAX_SECONDS:.0f} s: "
                            "give --seconds to render its beginning")
    _check_playable(path, notes, mapper, total_s)
    total = int(round((t + tail_s) * fs)) if total_s is None else int(round(total_s * fs))
    return timed, total


def _check_playable(path, notes, mapper, total_s) -> None:
    """A file none of whose notes the map plays would render silence: say so instead."""
    within = "" if total_s is None else f" in its first {total_s:g} s"
    if not notes:
        raise MidiFileError(f"{path}: no notes to play{within} (no note-on with a velocity above 0)")
    playable = mapper.bank.note_preset.max(axis=0) >= 0  # struck or rubbed: a bank bowl plays the key
    if not any(playable[n] for n in notes):
        keys = [n for n in range(128) if playable[n]]
        span = f"keys {keys[0]} to {keys[-1]}" if keys else "no key"
        raise MidiFileError(f"{path}: none of its notes ({min(notes)} to {max(notes)}){within} is in the "
                            f"bank's range: {span} play with this map (--midi-map max_shift_semitones, --keys)")
