"""Test MIDI files: A = strikes at 0.1, 1.0, 2.0 s; B = a different pattern (so the two tracks differ)."""
import mido, sys
from pathlib import Path
out = Path(sys.argv[1] if len(sys.argv) > 1 else "/tmp/ardour-study/midi")
out.mkdir(parents=True, exist_ok=True)
TPB = 480  # 120 bpm: 960 ticks per second
def make(name, notes):  # notes: (start_s, dur_s, note, vel)
    ev = []
    for t, d, n, v in notes:
        ev.append((round(t * 960), mido.Message("note_on", note=n, velocity=v)))
        ev.append((round((t + d) * 960), mido.Message("note_off", note=n, velocity=0)))
    ev.sort(key=lambda e: (e[0], e[1].type == "note_on"))
    mf = mido.MidiFile(ticks_per_beat=TPB); tr = mido.MidiTrack(); mf.tracks.append(tr)
    tr.append(mido.MetaMessage("set_tempo", tempo=500000)); now = 0
    for tick, m in ev:
        tr.append(m.copy(time=tick - now)); now = tick
    tr.append(mido.MetaMessage("end_of_track", time=0))
    mf.save(out / name); print(out / name)
make("A.mid", [(0.1, 0.8, 60, 110), (1.0, 0.8, 64, 100), (2.0, 0.8, 67, 120)])
make("B.mid", [(0.2, 0.8, 55, 115), (1.3, 0.8, 62, 105), (2.3, 0.8, 69, 120)])
# C: controllers (CC 4 = 127 rub inside, CC 1 = 100 force, channel pressure 90, pitch bend +2000) then a note
mf = mido.MidiFile(ticks_per_beat=TPB); tr = mido.MidiTrack(); mf.tracks.append(tr)
tr.append(mido.MetaMessage("set_tempo", tempo=500000))
tr.append(mido.Message("control_change", control=4, value=127, time=96))
tr.append(mido.Message("control_change", control=1, value=100, time=96))
tr.append(mido.Message("aftertouch", value=90, time=96))
tr.append(mido.Message("pitchwheel", pitch=2000, time=96))
tr.append(mido.Message("note_on", note=60, velocity=40, time=96))
tr.append(mido.Message("note_off", note=60, velocity=0, time=960))
tr.append(mido.MetaMessage("end_of_track", time=0))
mf.save(out / "C.mid"); print(out / "C.mid")
