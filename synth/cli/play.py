"""``singingbowl play`` and ``singingbowl devices``: the instrument live, and what it can play through."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

from .options import BY_ID, DEFAULTS, _error, _midi_map, _param, _ranged, _tail, _tuning_options, count


def add_parser(sub) -> None:
    """The ``play`` and ``devices`` commands' options."""
    p = sub.add_parser("play", help="play live: audio out, MIDI and OSC in (until Ctrl-C)",
                       description="Play the instrument live through PortAudio, controlled by MIDI and OSC.")
    p.add_argument("--device", help="output device index or name (see 'singingbowl devices')")
    p.add_argument("--sample-rate", type=_ranged("--sample-rate (Hz)", 8000, 384000, int), default=48000,
                   help="Hz (default %(default)s)")
    p.add_argument("--blocksize", type=_ranged("--blocksize", 16, 8192, int), default=128,
                   help="frames per audio callback (default %(default)s)")
    p.add_argument("--latency", default="low", help="suggested output latency: low, high or seconds (default low)")
    p.add_argument("--voices", type=_ranged("--voices", 1, 64, int), default=8, help="voices (default 8)")
    p.add_argument("--bowl", default=DEFAULTS["bowl"], help="bowl preset of every voice at start")
    p.add_argument("--puja", default=DEFAULTS["puja"], help="puja preset of every voice at start")
    p.add_argument("--gain-db", type=_param("--gain-db", "gain"), default=BY_ID["gain"].default,
                   help="output gain, dB (default %(default)s)")
    p.add_argument("--osc-port", type=_ranged("--osc-port", 0, 65535, int), help="listen for OSC on this UDP port")
    p.add_argument("--osc-host", default="127.0.0.1", help="OSC address to listen on (default 127.0.0.1)")
    p.add_argument("--midi-port", metavar="NAME", help="open this MIDI input port (part of its name)")
    p.add_argument("--midi-virtual", metavar="NAME", help="create a virtual MIDI input port with this name")
    p.add_argument("--midi-api", choices=["auto", "jack", "alsa"], default="auto",
                   help="rtmidi backend (default: auto; 'jack' where there is no ALSA sequencer)")
    p.add_argument("--midi-map", metavar="FILE.toml", help="MIDI mapping file (default: the built-in map)")
    _tuning_options(p)
    p.add_argument("--seconds", type=_ranged("--seconds", 0.0, 1e7, lo_open=True), default=None,
                   help="stop after this many seconds (default: run until Ctrl-C)")
    p.add_argument("--tail", type=_tail, default=None, metavar="auto|S",
                   help="with --seconds: after it the sticks lift and the bowls ring S seconds (auto: 3), then "
                        "fade out")
    p.add_argument("--quiet", action="store_true", help="do not print xruns and CPU load every second")
    p.add_argument("--reconnect", action="store_true",
                   help="when the audio server goes away (JACK quit or restarted), wait for it and play on with the "
                        "instrument as it was: presets, parameters and the bowls' motion (default: say so and exit "
                        "1); MIDI and OSC ports are opened again, --seconds counts again from the reconnection")
    p.add_argument("--resume-state", metavar="FILE.json", help=argparse.SUPPRESS)  # what --reconnect hands on
    p.add_argument("--ui", metavar="[HOST:]PORT", nargs="?", const="127.0.0.1:0", default=None,
                   help="serve a control panel to a browser (default 127.0.0.1 and a free port; it prints the URL; "
                        "another address than loopback needs the token the URL carries)")
    sub.add_parser("devices", help="list audio output devices and MIDI input ports")


def run_devices(args) -> int:
    from singingbowl.synth.live.stream import AudioUnavailable, output_devices

    try:
        rows = output_devices()
    except AudioUnavailable as exc:
        print(f"singingbowl: {exc}", file=sys.stderr)
        rows = None
    if rows is not None:
        print("audio output devices:" if rows else "audio output devices: none (start JACK or connect a sound card)")
        for index, name, api, channels, rate in rows:
            print(f"  {index:3d}  {name}  [{api}, {channels} out, {rate:.0f} Hz]")
    try:
        from singingbowl.synth.live.midiin import input_port_names

        names = input_port_names("auto")
        print("MIDI input ports:" if names else "MIDI input ports: none")
        for name in names:
            print(f"  {name}")
    except Exception as exc:  # noqa: BLE001 - report any MIDI backend trouble in one line
        print(f"MIDI: unavailable: {exc}", file=sys.stderr)
    return 0 if rows is not None else 2


def run(args, parser) -> int:
    import logging
    import signal

    from singingbowl import PresetError
    from singingbowl.synth import commands as C
    from singingbowl.synth.processor import Processor
    from singingbowl.synth.live.stream import STOP_TIMEOUT_S, AudioUnavailable, RealtimeStream

    logging.basicConfig(level=logging.WARNING, format="%(name)s: %(message)s")
    latency = args.latency
    if latency not in ("low", "high"):
        try:
            latency = float(latency)
        except ValueError:
            parser.error(f"--latency must be low, high or a number of seconds, got {args.latency!r}")
    # the MIDI map and its tuning files are read before anything starts, a MIDI input or not
    from singingbowl.synth.midi import MidiMapError
    from singingbowl.synth.tuning import TuningError

    try:
        mapping = _midi_map(args)
    except (MidiMapError, TuningError) as exc:
        return _error(str(exc))
    map_options = [o for o, v in (("--midi-map", args.midi_map), ("--tuning", args.tuning),
                                  ("--keyboard-map", args.keyboard_map), ("--a4", args.a4),
                                  ("--reference-pitch", args.reference_pitch), ("--keys", args.keys),
                                  ("--mpe", args.mpe)) if v is not None]
    if map_options and not (args.midi_port or args.midi_virtual):
        print(f"singingbowl: warning: {', '.join(map_options)} act on MIDI input: give --midi-port or "
              "--midi-virtual to play from MIDI", file=sys.stderr)
    try:
        proc = Processor(voices=args.voices, bowl=args.bowl, puja=args.puja)
        proc.prepare(float(args.sample_rate), max(args.blocksize, 1024), live=True)
        proc.send("/gain", args.gain_db)
    except PresetError as exc:
        return _error(str(exc))
    try:
        session = _nsm_session(proc, args)
    except _SessionFailed:
        return 2
    pool = proc.pool
    pool.glob[C.G_GAIN] = pool.glob[C.G_GAIN_T]  # start at the gain, no ramp
    if args.resume_state:
        try:
            device = _resume(proc, args.resume_state)
        except (OSError, ValueError) as exc:
            return _error(f"--resume-state {args.resume_state}: {exc}")
    pool.render(0)  # compile and warm the block with the exact types the callback uses
    osc = midi = panel = None
    started = False
    try:
        if args.resume_state:  # --reconnect: the server is waited for
            stream = _stream_when_back(pool, args, latency, device)
            started = True
        else:
            stream = RealtimeStream(pool, args.device, args.blocksize, latency)
        if args.osc_port is not None:
            from singingbowl.synth.live.osc import OscControl

            osc = OscControl(proc, args.osc_host, args.osc_port).start()
            print(f"OSC on {osc.host}:{osc.port}")
        if args.midi_port or args.midi_virtual:
            from singingbowl.synth.live.midiin import MidiInput

            mapping = session.mapping if session and session.mapping else mapping
            midi = MidiInput(proc, mapping, port=args.midi_port, virtual=args.midi_virtual, api=args.midi_api).start()
            print(f"MIDI in: {midi.port_name}")
        if not started:
            stream.start()
        if args.ui is not None:
            from singingbowl.synth.live.panel import Panel, PanelUnavailable, parse_listen

            try:
                panel = Panel(proc, stream, *parse_listen(args.ui)).start()
            except (PanelUnavailable, ValueError) as exc:
                raise OSError(str(exc)) from None
            print(f"panel: {panel.url}", flush=True)
        if midi is not None:
            from singingbowl.synth.live.jack import ONE_LIBJACK_FIX, libjack_copies

            copies = libjack_copies()
            if len(copies) > 1:
                print(f"singingbowl: warning: {len(copies)} copies of libjack are loaded (python-rtmidi's own and "
                      f"the system's): two JACK clients; for one, {ONE_LIBJACK_FIX}", file=sys.stderr)
    except (AudioUnavailable, OSError, ValueError) as exc:
        print(f"singingbowl: {exc}", file=sys.stderr)
        if osc:
            osc.stop()
        if panel:
            panel.stop()
        return 2
    block_ms = 1e3 * args.blocksize / args.sample_rate
    print(f"playing: {count(args.voices, 'voice')}, {args.sample_rate} Hz, blocks of {args.blocksize} frames "
          f"({block_ms:.1f} ms), output latency {stream.output_latency() * 1e3:.1f} ms (the device's, as PortAudio "
          "reports it); Ctrl-C to stop")
    stopping = []
    for sig in (signal.SIGINT, signal.SIGTERM):  # either ends the performance with its summary
        signal.signal(sig, lambda *a: stopping.append(1))
    t0 = time.monotonic()
    clipped_seen = 0
    lost = False
    status_every = 0.25 if args.quiet else 1.0
    next_status = t0 + min(status_every, args.seconds or status_every)
    try:
        while not stopping and (args.seconds is None or time.monotonic() - t0 < args.seconds):
            time.sleep(0.05)  # the server's loss is seen within a tenth of a second of its bound
            if stream.lost():
                lost = True
                then = ("waiting for it to come back (--reconnect)" if args.reconnect and session is None
                        else "stopping")
                print(f"singingbowl: lost the audio server: no audio block for {stream.silent_for():.1f} s (JACK "
                      f"quit or restarted?); {then}", file=sys.stderr, flush=True)
                break
            if time.monotonic() < next_status:
                continue
            next_status += status_every
            clipped = int(pool.stats[C.S_CLIPPED])
            if clipped > clipped_seen:  # said as it happens, also with --quiet
                print(f"singingbowl: clipping: {clipped - clipped_seen} samples limited to full scale; lower the "
                      "gain (--gain-db, /gain)", file=sys.stderr, flush=True)
                clipped_seen = clipped
            if not args.quiet:
                extra = f"  {osc.summary()}" if osc else ""
                if midi:
                    extra += f"  {midi.summary()}"
                if panel:
                    extra += f"  {panel.summary()}"
                print(f"t={time.monotonic() - t0:6.1f} s  xruns {stream.xruns}  cpu {100 * stream.cpu_load():5.1f} %"
                      f"  resets {int(pool.stats[C.S_RESETS])}  clipped {clipped}{extra}", flush=True)
        if args.seconds is not None and not stopping and not lost:
            _ring_out(proc, args.tail)
        # the summary first: what follows talks to a server that may be going away
        summary = [f"xruns {stream.xruns}", f"voices reset {int(pool.stats[C.S_RESETS])}",
                   f"clipped samples {int(pool.stats[C.S_CLIPPED])}"]
        if osc:
            summary.append(osc.summary())
        if midi:
            summary.append(midi.summary())
        if panel:
            summary.append(panel.summary())
        print(f"stopped after {time.monotonic() - t0:.1f} s: {', '.join(summary)}", flush=True)
    finally:
        # a lost server: the stream is dropped, not closed (closing a JACK client of a dead server fails
        # PortAudio's assertion), and the process leaves without PortAudio's clean-up, which would do the same
        stream.stop(abort=lost, close=not lost)
        resume = (_save_for_resume(proc, stream) if lost and args.reconnect and session is None and not stopping
                  else None)
        if osc:
            osc.stop()
        if midi:
            midi.stop()
        if panel:
            panel.stop()
        if session:
            session.client.stop()
    status = 1 if lost else 0
    if stream.stop_hung:
        print(f"singingbowl: PortAudio did not stop within {STOP_TIMEOUT_S:g} s; exiting without closing it",
              file=sys.stderr, flush=True)
    if resume:
        # a fresh process (a fresh PortAudio and libjack: this one's still hold the dead server's client)
        # that waits for the server and resumes the instrument where it was
        again = _without_resume(args.argv)
        sys.stdout.flush()
        sys.stderr.flush()
        os.execv(sys.executable, [sys.executable, "-m", "singingbowl", *again, "--resume-state", resume])
    if lost or stream.stop_hung:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status or 1)
    return status


def _save_for_resume(proc, stream):
    """The whole instrument (presets, parameters, the bowls' motion) and the device it played on, in a file
    for the process that reconnects; its path, or None (said) when it cannot be written."""
    import tempfile

    try:
        fd, path = tempfile.mkstemp(prefix="singingbowl-resume-", suffix=".json")
        with os.fdopen(fd, "w") as f:
            json.dump({"instrument": proc.get_state(vibration=True), "device": stream.device_identity()}, f,
                      default=lambda x: x.tolist())
        return path
    except (OSError, TypeError, ValueError) as exc:
        print(f"singingbowl: cannot keep the instrument's state to reconnect ({exc}); stopping", file=sys.stderr)
        return None


def _without_resume(argv):
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
        elif a == "--resume-state":
            skip = True
        elif not a.startswith("--resume-state="):
            out.append(a)
    return out


def _resume(proc, path):
    """The instrument as the process that lost its server left it (--reconnect), from ``path`` (removed);
    returns the device it played on (``{"name", "hostapi"}``), which the reconnection waits for."""
    with open(path) as f:
        saved = json.load(f)
    os.remove(path)
    if not isinstance(saved, dict) or not isinstance(saved.get("instrument"), dict):
        raise ValueError("not a state that play --reconnect wrote")
    state = saved["instrument"]
    proc.set_state(state, apply_now=True)
    print(f"resumed: the instrument as it was (gain {state.get('gain', float('nan')):+.1f} dB, "
          f"{count(len(state.get('voices', [])), 'voice')}, the bowls' motion)", flush=True)
    return saved.get("device") or {}


def _stream_when_back(pool, args, latency, device):
    """A started stream on ``device`` (``{"name", "hostapi"}``: the one the server was lost on, not
    another that PortAudio finds meanwhile), once it is there again (tried every half second, PortAudio
    started again each time so that it sees a server started after it); said once while waiting."""
    from singingbowl.synth.live.stream import AudioUnavailable, RealtimeStream, find_device, rescan_devices

    t0 = time.monotonic()
    said = False
    while True:
        try:
            index = find_device(device.get("name"), device.get("hostapi")) if device else args.device
            if index is None:
                raise AudioUnavailable(f"no device {device.get('name')!r} of {device.get('hostapi')} yet")
            stream = RealtimeStream(pool, index, args.blocksize, latency)
            stream.start()
            print(f"reconnected after {time.monotonic() - t0:.1f} s", flush=True)
            return stream
        except AudioUnavailable as exc:
            if not said:
                print(f"singingbowl: waiting for the audio server ({exc})", file=sys.stderr, flush=True)
                said = True
        time.sleep(0.5)
        rescan_devices()


class _SessionFailed(Exception):
    """The session manager could not be reached or did not open a session (said in one line)."""


class _Session:
    """``play`` under a session manager: its client, and the MIDI map the session holds."""

    def __init__(self):
        self.client = None
        self.mapping = None


def _nsm_session(proc, args):
    """Under NSM (``NSM_URL`` set): announce, wait for the session to open, take its client id as the
    JACK client name and restore its state. None without NSM; :class:`_SessionFailed` after a one-line
    error."""
    import os

    url = os.environ.get("NSM_URL")
    if not url:
        return None
    from singingbowl.synth.live.jack import set_portaudio_client_name
    from singingbowl.synth.live.nsm import NsmClient, NsmError, read_state, write_state

    session = _Session()

    def load(folder):
        state, mapping = read_state(folder)
        if state is not None:
            proc.set_state(state)
            session.mapping = mapping

    def save(folder):
        write_state(folder, proc, session.mapping or _midi_map(args))

    try:
        session.client = NsmClient(url, save, load).start()
    except (NsmError, OSError) as exc:
        print(f"singingbowl: {exc}", file=sys.stderr)
        raise _SessionFailed from None
    named = set_portaudio_client_name(session.client.client_id)
    print(f"NSM: session client {session.client.client_id} ({session.client.path})"
          + ("" if named else "; PortAudio keeps its own JACK client name"), flush=True)
    return session


def _ring_out(proc, tail_s) -> None:
    """``play --seconds``: every stick lifts and the bowls ring for ``tail_s`` (auto: 3 s), then the
    gain fades out (10 ms), so that the performance does not end on a cut."""
    from singingbowl.synth import commands as C

    proc.send("/bowl/*/lift")
    time.sleep(3.0 if tail_s is None else tail_s)
    proc.pool.post(C.CMD_GAIN, -1, 0.0)  # smoothed: 10 ms to silence
    time.sleep(0.05)
