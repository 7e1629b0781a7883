"""The browser panel of ``play --ui``: what it sends takes OSC's path, what it shows follows the instrument,
other origins and hostile clients change nothing; tested in headless Chromium (Debian's ``chromium``,
driven by playwright) where it is installed."""

import asyncio
import json
import shutil
import socket
import time

import numpy as np
import pytest

from singingbowl.synth import commands as C
from singingbowl.synth.live.panel import Panel, check_message, parse_listen
from singingbowl.synth.processor import Processor
from helpers import xruns_beyond_floor

#: the stream's xruns with the page closed are counted over this long, s (the open page's over 20 s)
FLOOR_S = 10.0

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def _prepared(live=True, voices=2):
    p = Processor(voices=voices)
    p.prepare(48000.0, 256, live=live)
    return p


def _origin(panel):
    return panel.url.split("?")[0].rstrip("/")


def test_listen_addresses_and_messages_are_checked():
    assert parse_listen("8080") == ("127.0.0.1", 8080) and parse_listen("0.0.0.0:9") == ("0.0.0.0", 9)
    assert parse_listen("[::1]:7") == ("::1", 7)
    with pytest.raises(ValueError, match="HOST"):
        parse_listen("a:b")
    assert check_message('{"address": "/bowl/0/force", "args": [3]}') == ("/bowl/0/force", [3])
    for bad in ("x", "[]", '{"address": 3}', '{"address": "bowl"}', '{"address": "/a", "args": {}}',
                '{"address": "/a", "args": [[1]]}', '{"address": "/a", "args": [true]}',
                '{"address": "/a", "args": ["' + "x" * 300 + '"]}', '{"address": "/a", "args": ' + "[" * 5000 + "]" * 5000 + "}"):
        with pytest.raises(ValueError):
            check_message(bad)


def test_other_origins_and_missing_tokens_are_refused_and_hostile_clients_change_nothing():
    import aiohttp

    p = _prepared()
    with Panel(p) as panel:
        assert panel.token is None and panel.url.startswith("http://127.0.0.1:")

        async def run():
            async with aiohttp.ClientSession() as s:
                for origin in ("http://evil.example", "null", None):
                    headers = {"Origin": origin} if origin else {}
                    with pytest.raises(aiohttp.WSServerHandshakeError) as info:
                        async with s.ws_connect(panel.url + "ws", headers=headers):
                            pass
                    assert info.value.status == 403
                # many clients; one sends garbage, one disconnects in the middle of a frame
                good = [await s.ws_connect(panel.url + "ws", headers={"Origin": _origin(panel)}) for _ in range(5)]
                for ws in good:
                    assert json.loads((await ws.receive()).data)["type"] == "hello"
                await good[0].send_str("not json")
                await good[0].send_bytes(b"\x00" * 10)
                await good[0].send_str(json.dumps({"address": "/bowl/0/force", "args": [500.0]}))  # out of range
                await good[0].send_str(json.dumps({"address": "/bowl/9/force", "args": [1.0]}))  # no such voice
                await good[1].send_str(json.dumps({"address": "/bowl/0/force", "args": [5.0]}))
                await good[1].close()
                await good[2].close()
                return [ws for ws in good[3:]]

        rest = asyncio.run(run())
        del rest
        # a raw TCP client: a WebSocket upgrade, then half a frame, then gone
        host, port = "127.0.0.1", panel.port
        with socket.create_connection((host, port)) as raw:
            raw.sendall((f"GET /ws HTTP/1.1\r\nHost: {host}:{port}\r\nOrigin: http://{host}:{port}\r\n"
                         "Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                         "Sec-WebSocket-Version: 13\r\n\r\n").encode())
            time.sleep(0.2)
            raw.sendall(b"\x81\xfe\x10\x00" + b"\x00" * 100)  # a masked text frame of 4096 bytes, cut short
        time.sleep(0.3)
        p.pool.render(256)
        assert p.pool.ctrl[0, C.K_FORCE_T] == 5.0, "the one good message was applied"
        assert panel.rejected["bad_origin"] == 3 and panel.rejected["malformed"] >= 2
        assert panel.rejected["bad_message"] == 2 and panel.applied == 1
        assert panel.clients >= 5

        async def still_serves():
            async with aiohttp.ClientSession() as s:
                async with s.ws_connect(panel.url + "ws", headers={"Origin": _origin(panel)}) as ws:
                    assert json.loads((await ws.receive()).data)["type"] == "hello"
                    assert json.loads((await ws.receive()).data)["type"] == "state"

        asyncio.run(still_serves())
    away = Panel(p, host="0.0.0.0", port=0)
    assert away.token and f"token={away.token}" in away.url, "another address than loopback needs a token"
    with away:
        async def no_token():
            async with aiohttp.ClientSession() as s:
                async with s.get(f"http://127.0.0.1:{away.port}/") as r:
                    assert r.status == 403
                async with s.get(f"http://127.0.0.1:{away.port}/?token={away.token}") as r:
                    assert r.status == 200
        asyncio.run(no_token())


def _browser():
    if CHROMIUM is None:
        pytest.skip("Debian's chromium is needed to test the panel in a browser: apt-get install chromium")
    sync_api = pytest.importorskip("playwright.sync_api", reason="pip install playwright (no browser download)")
    return sync_api


def _set_slider(page, param, value, info):
    """Move a panel slider to ``value`` as a hand does (an input event), in the page's own scale."""
    x = 1000 * (value - info["min"]) / (info["max"] - info["min"])
    page.eval_on_selector(f"#param-{param}", "(el, x) => { el.value = x; el.dispatchEvent(new Event('input')); }", x)


def test_the_panel_in_a_browser_plays_as_osc_does(tmp_path):
    """Offline, block by block: pressing voice 0 and moving its force and speed sliders on the page gives
    the same samples as the same messages sent as OSC would (both go through Processor.send)."""
    sync_api = _browser()
    from singingbowl.params import BY_ID

    p = _prepared(live=False)
    with Panel(p) as panel, sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        page = browser.new_context(bypass_csp=True).new_page()  # the page's CSP forbids the test's eval
        page.goto(panel.url)
        page.wait_for_selector("#param-force")
        page.wait_for_function("document.querySelector('#status').textContent === 'connected'")
        page.click("#press")
        force = {"min": BY_ID["force"].minimum, "max": BY_ID["force"].maximum}
        speed = {"min": BY_ID["speed"].minimum, "max": BY_ID["speed"].maximum}
        _set_slider(page, "force", 4.0, force)
        _set_slider(page, "speed", 0.3, speed)
        deadline = time.monotonic() + 10
        while panel.applied < 3 and time.monotonic() < deadline:
            time.sleep(0.02)
        assert panel.applied == 3, panel.rejected
        out = p.render_messages([], 48000)
        browser.close()
    q = _prepared(live=False)
    for address, args in (("/bowl/0/press", ()), ("/bowl/0/force", (4.0,)), ("/bowl/0/speed", (0.3,))):
        q.send(address, *args)
    ref = q.render_messages([], 48000)
    assert np.abs(ref).max() > 0 and np.array_equal(out, ref), "the panel's messages are OSC's"


@pytest.mark.realtime
def test_the_panel_of_play_on_jack_shows_midi_refuses_other_origins_and_keeps_the_stream(jack_server, tmp_path):
    """``play``'s parts on a private JACK server with the panel in Chromium: the page presses a voice and
    moves its force; a MIDI controller moves the force slider on the page; a page from another origin
    cannot open the panel's WebSocket; 20 s with the page open add no xruns above the floor measured with
    it closed, and the process's memory stays flat."""
    sync_api = _browser()
    import resource

    from singingbowl.params import BY_ID
    from singingbowl.synth.midi import MidiMapper
    from singingbowl.synth.live.stream import RealtimeStream

    p = _prepared(live=True, voices=4)
    p.send("/gain", -14.0)
    stream = RealtimeStream(p.pool, blocksize=256).start()
    mapper = MidiMapper(p, live=True)
    # another web page the user has open: served from another origin (another port of this machine)
    import http.server
    import threading

    (tmp_path / "index.html").write_text("<p>elsewhere</p>")
    handler = lambda *a: http.server.SimpleHTTPRequestHandler(*a, directory=str(tmp_path))  # noqa: E731
    site = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=site.serve_forever, daemon=True).start()
    elsewhere = f"http://127.0.0.1:{site.server_address[1]}/index.html"
    try:
        time.sleep(0.5)
        x0 = stream.xruns
        time.sleep(FLOOR_S)
        floor = stream.xruns - x0
        with Panel(p, stream) as panel, sync_api.sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
            page = browser.new_context(bypass_csp=True).new_page()  # the page's CSP forbids the test's eval
            page.goto(panel.url)
            page.wait_for_function("document.querySelector('#status').textContent === 'connected'")
            page.click("#press")
            _set_slider(page, "force", 6.0, {"min": BY_ID["force"].minimum, "max": BY_ID["force"].maximum})
            page.wait_for_function("document.querySelector('.voice-row.pressing') !== null", timeout=5000)
            assert p.pool.ctrl[0, C.K_FORCE_T] == 6.0
            # a MIDI note rubs voice 0's bowl... the map's own voice; its controller moves the slider on the page
            mapper.feed(0x90, 62, 30)
            rubbing = [v for v in range(4) if mapper.vs[v, 2] != 0.0][0]
            page.click(f"#voice-{rubbing}")
            mapper.feed(0xB0, 1, 127)  # CC 1 to the top: force_max_n
            page.wait_for_function("document.querySelector('#param-force').nextElementSibling.textContent"
                                   ".startsWith('16.00')", timeout=5000)
            # another origin: a page served elsewhere cannot talk to the panel
            other = browser.new_page()
            other.goto(elsewhere)
            opened = other.evaluate("""(url) => new Promise((done) => {
                const ws = new WebSocket(url);
                ws.onopen = () => done('open');
                ws.onerror = () => done('refused');
                setTimeout(() => done('timeout'), 3000);
            })""", f"ws://127.0.0.1:{panel.port}/ws")
            assert opened == "refused" and panel.rejected["bad_origin"] >= 1
            rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
            x1 = stream.xruns
            sent0 = panel.frames_sent
            time.sleep(20.0)
            xruns = stream.xruns - x1
            rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
            frames = panel.frames_sent - sent0
            browser.close()
    finally:
        stream.stop()
        site.shutdown()
    assert frames > 20 * 20, f"the panel refreshed {frames} times in 20 s"
    assert not xruns_beyond_floor(xruns, 20.0, floor, FLOOR_S), (
        f"{xruns} xruns in 20 s with the panel open, floor {floor} in {FLOOR_S:.0f} s")
    assert rss1 - rss0 < 20_000, f"the process grew by {rss1 - rss0} kB in 20 s"
    assert p.pool.stats[C.S_RESETS] == 0 and p.pool.stats[C.S_NONFINITE] == 0
