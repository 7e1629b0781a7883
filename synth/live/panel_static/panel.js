// The singingbowl panel: controls made from the instrument's parameter table, pictures from its state.
// No framework, no build step: the page talks to `singingbowl play --ui` over one WebSocket.
"use strict";

const $ = (id) => document.getElementById(id);
let ws = null;
let hello = null;
let voice = 0;
let last = null;
let map = null;
const dragging = new Set();
const sliders = {}; // parameter id -> {input, output, info}

// a parameter's OSC address: the known ones by name, any other by its id (per voice or global)
function addressOf(p, v) {
  const perVoice = { force: "force", speed: "speed", side: "side", contact_angle: "angle" };
  if (p.id in perVoice) return `/bowl/${v}/${perVoice[p.id]}`;
  if (p.id === "gain") return "/gain";
  return p.per_voice ? `/bowl/${v}/${p.id}` : `/${p.id}`;
}

function send(address, args) {
  if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify({ address, args: args || [] }));
}

function toValue(p, x) { // slider 0..1000 -> value, with the parameter's taper
  const t = x / 1000;
  if (p.taper === "log" && p.min > 0) return p.min * Math.pow(p.max / p.min, t);
  return p.min + t * (p.max - p.min);
}
function toSlider(p, value) {
  const v = Math.min(p.max, Math.max(p.min, value));
  if (p.taper === "log" && p.min > 0) return 1000 * Math.log(v / p.min) / Math.log(p.max / p.min);
  return p.max === p.min ? 0 : 1000 * (v - p.min) / (p.max - p.min);
}
function fmt(p, v) { return `${Number(v).toFixed(Math.abs(p.max - p.min) > 50 ? 1 : 2)} ${p.unit}`; }

function listenerArgs() {
  const l = sliders.listener_left, r = sliders.listener_right;
  return [toValue(l.info, +l.input.value), toValue(r.info, +r.input.value)];
}

function makeSlider(p, parent) {
  const label = document.createElement("label");
  label.textContent = p.name;
  label.title = `${p.id}: ${p.min} to ${p.max} ${p.unit} (default ${p.default})`;
  const input = document.createElement("input");
  input.type = "range"; input.min = 0; input.max = 1000; input.step = 1;
  input.value = toSlider(p, p.default);
  input.id = `param-${p.id}`;
  input.dataset.param = p.id;
  const output = document.createElement("output");
  output.textContent = fmt(p, p.default);
  input.addEventListener("pointerdown", () => dragging.add(p.id));
  input.addEventListener("pointerup", () => dragging.delete(p.id));
  input.addEventListener("change", () => dragging.delete(p.id));
  input.addEventListener("input", () => {
    const value = toValue(p, +input.value);
    output.textContent = fmt(p, value);
    if (p.id === "listener_left" || p.id === "listener_right") send("/listener", listenerArgs());
    else if (p.id !== "strike" && p.id !== "transpose") send(addressOf(p, voice), [value]);
  });
  label.append(input, output);
  parent.append(label);
  sliders[p.id] = { input, output, info: p };
}

function makeChoice(p, parent) {
  const label = document.createElement("label");
  label.textContent = p.name;
  const select = document.createElement("select");
  select.id = `param-${p.id}`;
  for (const c of p.choices) select.append(new Option(c, c));
  select.addEventListener("change", () => send(addressOf(p, voice), [select.value]));
  label.append(select, document.createElement("span"));
  parent.append(label);
  sliders[p.id] = { select, info: p };
}

function build(h) {
  hello = h;
  const vc = $("voice-controls"), gc = $("global-controls");
  vc.replaceChildren(); gc.replaceChildren();
  for (const p of h.params) {
    if (p.id === "bowl" || p.id === "puja" || p.id === "contact" || p.id === "transpose") continue; // below
    const parent = p.per_voice ? vc : gc;
    if (p.taper === "choice") makeChoice(p, parent);
    else if (p.taper !== "toggle") makeSlider(p, parent);
  }
  const bowl = $("bowl"), puja = $("puja");
  bowl.replaceChildren(...h.bowls.map((n) => new Option(n, n)));
  puja.replaceChildren(new Option("(the bowl's own)", ""), ...h.pujas.map((n) => new Option(n, n)));
  const list = $("voice-list");
  list.replaceChildren();
  for (let v = 0; v < h.voices; v++) {
    const row = document.createElement("div");
    row.className = "voice-row"; row.id = `voice-${v}`;
    row.innerHTML = `<span><span class="dot"></span> ${v}</span><span><span class="name"></span><div class="bar"></div></span>`;
    row.addEventListener("click", () => select(v));
    list.append(row);
  }
  const meters = $("meters");
  meters.replaceChildren();
  for (let c = 0; c < h.channels && c < 2; c++) {
    const m = document.createElement("div");
    m.className = "meter"; m.id = `meter-${c}`;
    m.innerHTML = `<span>${c === 0 ? "left" : "right"}</span><div class="track"><div class="rms"></div><div class="peak"></div></div><span class="text"></span>`;
    meters.append(m);
  }
  select(0);
}

function select(v) {
  voice = v;
  last = last && { ...last, voices: last.voices.map((x, k) => (k === v ? { ...x, bowl: null } : x)) };
  $("voice-number").textContent = v;
  document.querySelectorAll(".voice-row").forEach((r, k) => r.classList.toggle("selected", k === v));
  map = null;
  if (last) requestMap(last.voices[v]);
}

function requestMap(vs) {
  if (!vs || !vs.bowl) return;
  send("/panel/map", [vs.bowl, vs.puja]);
}

function dbWidth(db) { return Math.max(0, Math.min(100, 100 * (db + 60) / 60)); }

function show(s) {
  const changedBowl = !last || !last.voices[voice] || last.voices[voice].bowl !== s.voices[voice].bowl
    || last.voices[voice].puja !== s.voices[voice].puja;
  last = s;
  $("engine").textContent = `xruns ${s.xruns}  cpu ${(100 * s.cpu).toFixed(1)} %  resets ${s.resets}  ` +
    `clipped ${s.clipped}  panel ${s.applied} ok / ${s.refused} refused`;
  s.voices.forEach((vs, v) => {
    const row = $(`voice-${v}`);
    if (!row) return;
    row.classList.toggle("pressing", vs.on_rim);
    row.querySelector(".name").textContent = `${vs.bowl} ${vs.on_rim ? vs.force.toFixed(1) + " N" : ""}`;
    row.querySelector(".bar").style.width = `${Math.max(0, Math.min(100, (vs.energy_db + 120) / 1.2))}%`;
  });
  const vs = s.voices[voice];
  const set = (id, value) => {
    const c = sliders[id];
    if (!c || dragging.has(id) || c.input === undefined) return;
    c.input.value = toSlider(c.info, value);
    c.output.textContent = fmt(c.info, value);
  };
  set("force", vs.force_target); set("speed", vs.speed_target); set("gain", s.gain_db);
  set("contact_angle", vs.contact_angle_deg);
  if (s.listeners_deg.length >= 2) { set("listener_left", s.listeners_deg[0]); set("listener_right", s.listeners_deg[1]); }
  if (sliders.side && sliders.side.select && document.activeElement !== sliders.side.select)
    sliders.side.select.value = vs.side;
  s.meters.forEach((m, c) => {
    const el = $(`meter-${c}`);
    if (!el) return;
    el.querySelector(".rms").style.width = `${dbWidth(m.rms_db)}%`;
    el.querySelector(".peak").style.left = `${dbWidth(m.peak_db)}%`;
    el.querySelector(".text").textContent = `peak ${m.peak_db.toFixed(1)}  rms ${m.rms_db.toFixed(1)} dBFS`;
    el.classList.toggle("clip", m.peak_db > -0.1);
  });
  drawBowl(vs);
  drawMap(vs);
  if (changedBowl) {
    if ([...$("bowl").options].some((o) => o.value === vs.bowl)) $("bowl").value = vs.bowl;
    requestMap(vs);
  }
}

function drawBowl(vs) {
  const cv = $("bowl-view"), g = cv.getContext("2d");
  const w = cv.width, r = w * 0.38, cx = w / 2, cy = w / 2;
  g.clearRect(0, 0, w, w);
  g.strokeStyle = "#c8b27a"; g.lineWidth = 3;
  g.beginPath(); g.arc(cx, cy, r, 0, 2 * Math.PI); g.stroke();
  const level = Math.max(0, Math.min(1, (vs.energy_db + 120) / 100));
  for (let k = 0; k < 4; k++) { // (2,0): antinodes every 90 deg, nodes half-way
    for (const [offset, dash] of [[0, []], [45, [4, 4]]]) {
      const a = (vs.pattern_deg + offset + 90 * k) * Math.PI / 180;
      g.setLineDash(dash); g.strokeStyle = `rgba(230,230,230,${0.15 + 0.6 * level})`; g.lineWidth = 1;
      g.beginPath(); g.moveTo(cx, cy); g.lineTo(cx + r * Math.cos(a), cy - r * Math.sin(a)); g.stroke();
    }
  }
  g.setLineDash([]);
  const a = vs.angle_deg * Math.PI / 180, out = vs.side === "internal" ? -1 : 1;
  const rr = r + out * (vs.on_rim ? 8 : 20);
  g.fillStyle = vs.on_rim ? "#e6b35a" : "#777";
  g.beginPath(); g.arc(cx + rr * Math.cos(a), cy - rr * Math.sin(a), 7, 0, 2 * Math.PI); g.fill();
  g.fillStyle = "#aaa"; g.font = "12px system-ui";
  g.fillText(`${vs.on_rim ? "pressing" : "off the rim"}, ${vs.side}`, 8, 16);
  g.fillText(`${vs.force.toFixed(2)} N  ${vs.speed.toFixed(3)} m/s`, 8, w - 10);
}

function drawMap(vs) {
  const cv = $("map-view"), g = cv.getContext("2d");
  const w = cv.width, h = cv.height;
  g.clearRect(0, 0, w, h);
  if (!map) { g.fillStyle = "#777"; g.fillText("computing the map…", 10, 20); return; }
  const nf = map.forces.length, ns = map.speeds.length;
  let top = 1e-9;
  map.growth.flat().forEach((x) => { top = Math.max(top, Math.abs(x)); });
  const scale = (g) => Math.sign(g) * Math.log1p(Math.abs(g)) / Math.log1p(top); // growth spans decades
  for (let i = 0; i < nf; i++) for (let j = 0; j < ns; j++) {
    const x = scale(map.growth[i][j]);
    g.fillStyle = x > 0 ? `rgba(230,150,60,${0.25 + 0.75 * x})` : `rgba(70,110,170,${0.25 + 0.75 * -x})`;
    g.fillRect(j * w / ns, h - (i + 1) * h / nf, w / ns + 1, h / nf + 1);
  }
  const lf = (f) => Math.log(f / map.forces[0]) / Math.log(map.forces[nf - 1] / map.forces[0]);
  const ls = (s) => Math.log(s / map.speeds[0]) / Math.log(map.speeds[ns - 1] / map.speeds[0]);
  const f = Math.max(map.forces[0], vs.force_target), sp = Math.max(map.speeds[0], Math.abs(vs.speed_target));
  g.fillStyle = "white"; g.strokeStyle = "black";
  g.beginPath(); g.arc(ls(sp) * w, h - lf(f) * h, 6, 0, 2 * Math.PI); g.fill(); g.stroke();
  g.fillStyle = "#ddd"; g.fillText("force (N, log) ↑  speed (m/s, log) →", 6, 14);
  $("map-note").textContent = `${map.bowl} with ${map.puja || "its own puja"}: ${map.what}; dot: this voice`;
}

function connect() {
  ws = new WebSocket(`ws://${location.host}/ws${location.search}`);
  ws.onopen = () => { $("status").textContent = "connected"; $("status").className = "status ok"; };
  ws.onclose = () => {
    $("status").textContent = "disconnected: retrying"; $("status").className = "status bad";
    setTimeout(connect, 1000);
  };
  ws.onmessage = (e) => {
    const m = JSON.parse(e.data);
    if (m.type === "hello") build(m);
    else if (m.type === "state" && hello) show(m);
    else if (m.type === "map") { map = m; }
  };
}

$("panic").addEventListener("click", () => send("/panic"));
$("press").addEventListener("click", () => send(`/bowl/${voice}/press`));
$("lift").addEventListener("click", () => send(`/bowl/${voice}/lift`));
$("strike").addEventListener("click", () => {
  const s = sliders.strike, a = sliders.contact_angle;
  send(`/bowl/${voice}/strike`, [toValue(s.info, +s.input.value), toValue(a.info, +a.input.value)]);
});
$("load").addEventListener("click", () => {
  const bowl = $("bowl").value, t = Number($("transpose").value) || 0;
  const args = [bowl];
  if ($("puja").value || t) args.push($("puja").value || hello.own_puja[bowl]);
  if (t) args.push(t);
  send(`/bowl/${voice}/preset`, args);
});
connect();
