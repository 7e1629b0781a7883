"""The control panel of ``singingbowl play --ui``: an HTTP and WebSocket server for a browser.

The page (``panel_static/``: plain HTML, CSS and JavaScript shipped in the package, no build step, no
CDN) is made from the one parameter table (:data:`singingbowl.params.PARAMETERS`, sent to the page as
JSON): a parameter added there appears on the panel. What the page sends goes through the path OSC takes
(:meth:`singingbowl.synth.processor.Processor.send`, validated once), counted by reason; what it shows
(about 30 times a second) is read from the arrays the audio block writes: per voice whether the stick
presses, its force, speed and modal energy, the stick's place on the rim and the (2,0) pattern's
orientation; the output meters; xruns and CPU load. The audio thread never waits for the panel.

Safe on a shared network and beside other tabs: it listens on loopback by default; a WebSocket whose
``Origin`` is not the panel's own page is refused (a page the user visits elsewhere cannot play the
instrument); listening on another address needs a token, which the printed URL carries; every message is
checked (JSON object, address, at most 16 arguments of numbers or short strings, frames of at most
64 kB) and counted.

aiohttp runs in a thread of its own with its own event loop; preset loads (a file read) run in a
worker thread, in order.
"""

from __future__ import annotations

import asyncio
import json
import logging
import math
import secrets
import threading
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from importlib import resources

import numpy as np

from singingbowl.params import PARAMETERS

from .. import commands as C
from ..ratelog import RateLimitedLog

log = logging.getLogger("singingbowl.panel")

FRAME_S = 1 / 30  # the panel's refresh
MAX_MESSAGE = 64 * 1024  # bytes of one WebSocket frame
MAX_ARGS = 16
MAX_TEXT = 256
LOOPBACK = ("127.0.0.1", "::1", "localhost")


class PanelUnavailable(RuntimeError):
    """aiohttp is missing: the message says what to install."""


def _aiohttp():
    try:
        from aiohttp import WSMsgType, web
    except ImportError:
        raise PanelUnavailable("the panel needs aiohttp: pip install aiohttp") from None
    return web, WSMsgType


def parse_listen(text: str):
    """``[HOST:]PORT`` -> ``(host, port)``; loopback when no host is given."""
    text = str(text).strip()
    host, _, port = text.rpartition(":")
    host = host.strip("[]") or "127.0.0.1"
    try:
        port = int(port)
    except ValueError:
        raise ValueError(f"--ui {text!r}: expected [HOST:]PORT, e.g. 8080 or 0.0.0.0:8080") from None
    if not 0 <= port <= 65535:
        raise ValueError(f"--ui {text!r}: the port must be 0 to 65535")
    return host, port


def check_message(data):
    """``(address, args)`` from a panel's JSON text, or ValueError naming what is wrong."""
    try:
        msg = json.loads(data)
    except (ValueError, RecursionError):
        raise ValueError("not JSON") from None
    if not isinstance(msg, dict) or not isinstance(msg.get("address"), str):
        raise ValueError("expected an object with an address")
    address = msg["address"]
    args = msg.get("args", [])
    if len(address) > MAX_TEXT or not address.startswith("/"):
        raise ValueError("the address must start with / (at most 256 characters)")
    if not isinstance(args, list) or len(args) > MAX_ARGS:
        raise ValueError(f"args must be a list of at most {MAX_ARGS}")
    for x in args:
        if isinstance(x, bool) or not isinstance(x, (int, float, str)):
            raise ValueError("an argument must be a number or a string")
        if isinstance(x, str) and len(x) > MAX_TEXT:
            raise ValueError("a string argument is longer than 256 characters")
        if isinstance(x, float) and not math.isfinite(x):
            raise ValueError("an argument is not finite")
    return address, args


class Panel:
    """The panel of a running instrument.

    Parameters
    ----------
    processor : singingbowl.synth.processor.Processor
        The instrument (prepared, live).
    stream : optional
        The real-time stream (its xruns and CPU load are shown).
    host, port : str, int
        Where to listen (port 0: a free one; see :attr:`url`).
    token : str, optional
        Required from clients (in the URL); default: none on loopback, a random one elsewhere.
    """

    def __init__(self, processor, stream=None, host="127.0.0.1", port=0, token=None):
        web, _ = _aiohttp()
        self.processor = processor
        self.pool = processor.pool
        self.stream = stream
        self.host, self.port = host, port
        self.token = token if token is not None else (None if host in LOOPBACK else secrets.token_urlsafe(16))
        self.applied = 0
        self.rejected = Counter()  # reason -> messages (or connections) refused
        self.clients = 0
        self.frames_sent = 0
        self._log = RateLimitedLog(log, "panel")
        self._loads = ThreadPoolExecutor(1, thread_name_prefix="singingbowl-panel-loads")
        self._loop = None
        self._thread = None
        self._runner = None
        self._started = threading.Event()
        self._error = None
        self._sockets = set()
        self._web = web

    # -- what the page reads ---------------------------------------------------------
    def description(self) -> dict:
        """The page's controls: the parameter table, the voices, the presets."""
        from singingbowl.presets import available

        params = [{"id": p.id, "name": p.name, "unit": p.unit, "min": p.minimum, "max": p.maximum,
                   "default": p.default, "taper": p.taper, "per_voice": p.per_voice, "choices": list(p.choices)}
                  for p in PARAMETERS]
        from singingbowl import load_bowl

        bowls = available("bowls")
        own = {}
        for name in bowls:  # each bowl's own puja (its [play] table), for a transposed load
            try:
                own[name] = load_bowl(name).play_puja
            except Exception:  # noqa: BLE001 - a broken user preset is left out, not fatal
                continue
        return {"type": "hello", "params": params, "voices": self.processor.n_voices,
                "channels": self.pool.n_channels, "bowls": [b for b in bowls if b in own], "own_puja": own,
                "pujas": available("pujas"), "sample_rate": self.processor.sample_rate}

    def snapshot(self) -> dict:
        """What the block wrote, read without waiting for it (the values of one block or the next)."""
        pool = self.pool
        ctrl = pool.ctrl.copy()
        states = pool.arrays.states
        glob = pool.glob
        from singingbowl.layout import state_layout

        L = state_layout(pool.n_modes)  # every voice's state is padded to the pool's modes; (2,0) first
        voices = []
        for v in range(ctrl.shape[0]):
            bowl, puja = pool.presets[v] if pool.presets[v] is not None else (None, None)
            st = states[v].copy()
            angle = pattern = 0.0
            if bowl is not None:
                angle = math.degrees(math.atan2(st[L.sin_c], st[L.cos_c]))
                w = 2 * math.pi * 0.5 * float(bowl.frequency_a_hz[0] + bowl.frequency_b_hz[0])
                qa, va, qb, vb = st[L.qa], st[L.va] / w, st[L.qb], st[L.vb] / w
                # the principal axis of (q_A, q_B) over a period: the (2,0) pattern's orientation, whose
                # antinodes are at half its angle (cos 2 theta: A; sin 2 theta: B)
                m00, m11, m01 = qa * qa + va * va, qb * qb + vb * vb, qa * qb + va * vb
                pattern = math.degrees(0.5 * math.atan2(2 * m01, m00 - m11)) / 2
            energy = float(ctrl[v, C.K_ENERGY])
            voices.append({
                "pressed": bool(ctrl[v, C.K_PRESSED]), "on_rim": bool(ctrl[v, C.K_ON_RIM]),
                "force": float(ctrl[v, C.K_FORCE]), "force_target": float(ctrl[v, C.K_FORCE_T]),
                "speed": float(ctrl[v, C.K_SPEED]), "speed_target": float(ctrl[v, C.K_SPEED_T]),
                "side": "internal" if ctrl[v, C.K_SIDE_T] < 0 else "external",
                "energy_db": 10 * math.log10(energy) if energy > 0 else -200.0,
                "contact_angle_deg": math.degrees(float(ctrl[v, C.K_ANGLE])),
                "angle_deg": angle, "pattern_deg": pattern,
                "bowl": getattr(bowl, "name", ""), "puja": getattr(puja, "name", ""),
            })
        meters = []
        for c in range(min(2, pool.n_channels)):
            peak = float(glob[C.G_PEAK_0 + c])
            ms = float(glob[C.G_MS_0 + c])
            meters.append({"peak_db": 20 * math.log10(peak) if peak > 0 else -200.0,
                           "rms_db": 10 * math.log10(ms) if ms > 0 else -200.0})
        stream = self.stream
        listeners = [math.degrees(float(x)) for x in pool.arrays.azimuths[:2]]
        return {"type": "state", "voices": voices, "meters": meters, "listeners_deg": listeners,
                "gain_db": 20 * math.log10(max(float(glob[C.G_GAIN_T]), 1e-10)),
                "clipped": int(pool.stats[C.S_CLIPPED]), "resets": int(pool.stats[C.S_RESETS]),
                "xruns": int(stream.xruns) if stream is not None else 0,
                "cpu": float(stream.cpu_load()) if stream is not None else 0.0,
                "applied": self.applied, "refused": sum(self.rejected.values())}

    def playability(self, bowl: str, puja: str) -> dict:
        """The linear playability map of ``bowl`` rubbed outside with ``puja`` (growth rate per point)."""
        from singingbowl.maps import playability_map

        forces = list(np.geomspace(0.5, 16.0, 16))
        speeds = list(np.geomspace(0.05, 1.0, 16))
        m = playability_map(bowl, puja, "external", forces, speeds, workers=1)
        g = np.asarray(m.growth_rate, dtype=float)
        return {"type": "map", "bowl": bowl, "puja": puja, "forces": forces, "speeds": speeds,
                "growth": np.where(np.isfinite(g), g, 0.0).tolist(), "what": "linear check: growth rate, 1/s"}

    # -- what the page sends ---------------------------------------------------------
    def _reject(self, reason, text):
        self.rejected[reason] += 1
        self._log.warning(reason, text)

    def handle(self, address, args) -> bool:
        """Apply one message as OSC does (the same validation and counting); returns whether it was applied."""
        from .osc import apply_message

        if apply_message(self.processor, address, args, self._reject):
            self.applied += 1
            return True
        return False

    # -- the server ---------------------------------------------------------------
    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/" + (f"?token={self.token}" if self.token else "")

    def _authorised(self, request) -> bool:
        return self.token is None or secrets.compare_digest(request.query.get("token", ""), self.token)

    def _same_origin(self, request) -> bool:
        origin = request.headers.get("Origin")
        if origin is None:
            return False  # a browser always sends it on a WebSocket; anything else is not the panel
        return origin in (f"http://{request.host}", f"http://{request.headers.get('Host', '')}")

    async def _index(self, request):
        web = self._web
        if not self._authorised(request):
            self.rejected["bad_token"] += 1
            return web.Response(status=403, text="singingbowl panel: the URL's token is missing or wrong")
        html = resources.files("singingbowl.synth.live").joinpath("panel_static/index.html").read_text()
        return web.Response(text=html, content_type="text/html",
                            headers={"Content-Security-Policy": "default-src 'self'; connect-src 'self'",
                                     "X-Frame-Options": "DENY", "Cache-Control": "no-store"})

    async def _static(self, request):
        web = self._web
        name = request.match_info["name"]
        kinds = {"panel.js": "application/javascript", "panel.css": "text/css"}
        if name not in kinds:  # the names the page uses, nothing else (names from the network are names)
            return web.Response(status=404)
        text = resources.files("singingbowl.synth.live").joinpath(f"panel_static/{name}").read_text()
        return web.Response(text=text, content_type=kinds[name], headers={"Cache-Control": "no-store"})

    async def _ws(self, request):
        web, WSMsgType = _aiohttp()
        if not self._authorised(request):
            self.rejected["bad_token"] += 1
            return web.Response(status=403, text="token missing or wrong")
        if not self._same_origin(request):
            self._reject("bad_origin", f"a WebSocket from origin {request.headers.get('Origin')!r} refused")
            return web.Response(status=403, text="this panel answers its own page only")
        ws = web.WebSocketResponse(max_msg_size=MAX_MESSAGE, heartbeat=10.0)
        await ws.prepare(request)
        self.clients += 1
        self._sockets.add(ws)
        loop = asyncio.get_running_loop()
        try:
            await ws.send_str(json.dumps(self.description()))
            async for msg in ws:
                if msg.type != WSMsgType.TEXT:
                    if msg.type == WSMsgType.BINARY:
                        self._reject("malformed", "a binary frame ignored")
                    continue
                try:
                    address, args = check_message(msg.data)
                except ValueError as exc:
                    self._reject("malformed", f"a message ignored: {exc}")
                    continue
                if address == "/panel/map":  # the panel's own request: the map of a bowl and puja
                    try:
                        bowl, puja = str(args[0]), str(args[1])
                        reply = await loop.run_in_executor(self._loads, self.playability, bowl, puja)
                    except Exception as exc:  # noqa: BLE001 - a bad name is one refused message
                        self._reject("bad_message", f"/panel/map {args!r}: {exc}")
                        continue
                    try:
                        await ws.send_str(json.dumps(reply))
                    except (ConnectionError, RuntimeError):
                        break  # the page went away while the map was computed
                    continue
                # in order, off the event loop (a preset load reads a file)
                await loop.run_in_executor(self._loads, self.handle, address, args)
        finally:
            self._sockets.discard(ws)
        return ws

    async def _broadcast(self):
        while True:
            await asyncio.sleep(FRAME_S)
            if not self._sockets:
                continue
            try:
                text = json.dumps(self.snapshot())
            except Exception as exc:  # noqa: BLE001 - a display error must not stop the panel
                self._log.warning("internal_error", f"snapshot: {exc!r}")
                continue
            for ws in list(self._sockets):
                if ws.closed:
                    self._sockets.discard(ws)
                    continue
                try:
                    await ws.send_str(text)
                    self.frames_sent += 1
                except (ConnectionError, RuntimeError):
                    self._sockets.discard(ws)

    def _serve(self):
        web = self._web
        loop = asyncio.new_event_loop()
        self._loop = loop
        asyncio.set_event_loop(loop)
        app = web.Application(client_max_size=MAX_MESSAGE)
        app.router.add_get("/", self._index)
        app.router.add_get("/static/{name}", self._static)
        app.router.add_get("/ws", self._ws)
        runner = web.AppRunner(app, access_log=None, handle_signals=False)
        try:
            loop.run_until_complete(runner.setup())
            site = web.TCPSite(runner, self.host, self.port)
            loop.run_until_complete(site.start())
            self.port = site._server.sockets[0].getsockname()[1]
        except OSError as exc:
            self._error = OSError(f"panel: cannot listen on {self.host}:{self.port}: {exc.strerror}")
            self._started.set()
            return
        self._runner = runner
        task = loop.create_task(self._broadcast())
        self._started.set()
        try:
            loop.run_forever()
        finally:
            task.cancel()
            for ws in list(self._sockets):
                loop.run_until_complete(ws.close())
            loop.run_until_complete(runner.cleanup())
            loop.close()

    def start(self):
        self._thread = threading.Thread(target=self._serve, name="singingbowl-panel", daemon=True)
        self._thread.start()
        self._started.wait(10)
        if self._error:
            raise self._error
        return self

    def stop(self):
        if self._loop is not None and self._loop.is_running():
            self._loop.call_soon_threadsafe(self._loop.stop)
        if self._thread is not None:
            self._thread.join(timeout=5)
        self._loads.shutdown(wait=False)

    def summary(self) -> str:
        refused = sum(self.rejected.values())
        return f"panel {self.applied} ok / {refused} refused"

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()
