// ridepool replay viewer: plain <canvas> 2D, no library, no network, no WebGL.
//
// The data (crates/replay/src/blob.rs) is a gzip-compressed set of typed arrays embedded as
// base64; `meta.arrays` says where each array is. The state at time t follows the definitions
// of crates/replay/src/state.rs (the browser test checks both agree):
//  - a vehicle is moving if one of its legs has depart <= t < arrival at its last node;
//  - its load is the number of its requests with pickup <= t < dropoff;
//  - rebalancing = moving on a rebalancing leg; idle = not moving and load 0;
//  - a request waits if time <= t and neither its pickup nor its rejection is <= t.
"use strict";
(() => {
  const meta = JSON.parse(document.getElementById("meta").textContent);
  const $ = (id) => document.getElementById(id);
  const canvas = $("map");
  const ctx = canvas.getContext("2d");
  const PAL = {
    background: "#fafaf7", road: "#c3c6cc", idle: "#a0a6b0", empty: "#3478c6",
    rebalancing: "#8e44ad", load: ["#ffc400", "#f58220", "#de3c28", "#96142d"],
    wait: [[40, 170, 90], [240, 170, 20], [215, 40, 40]],
  };
  const S = {
    t: meta.fromMs, playing: false, speed: 60, selected: -1, view: null, dirtyRoads: true,
    errors: [], frames: [], loadMs: 0,
  };
  let D = null; // typed arrays
  let X = null; // derived indexes

  // ---------- time ----------
  const pad = (n) => String(n).padStart(2, "0");
  function clock(ms) {
    const s = Math.floor(ms / 1000);
    return pad(Math.floor(s / 3600)) + ":" + pad(Math.floor((s % 3600) / 60)) + ":" + pad(s % 60);
  }
  function parseClock(text) {
    const m = /^(\d{1,2}):(\d{2})(?::(\d{2}))?$/.exec(text || "");
    if (!m) return null;
    return ((+m[1]) * 3600 + (+m[2]) * 60 + (+(m[3] || 0))) * 1000;
  }
  // First index i in [lo, hi) with a[i] > v (a sorted ascending).
  function upper(a, v, lo = 0, hi = a.length) {
    while (lo < hi) { const m = (lo + hi) >> 1; if (a[m] <= v) lo = m + 1; else hi = m; }
    return lo;
  }

  // ---------- loading ----------
  async function load() {
    const t0 = performance.now();
    const b64 = $("data").textContent.trim();
    const bin = atob(b64);
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
    const buf = await new Response(stream).arrayBuffer();
    const kinds = { f32: Float32Array, u32: Uint32Array, i32: Int32Array };
    D = {};
    for (const a of meta.arrays) D[a.name] = new kinds[a.kind](buf, a.offset, a.len);
    prepare();
    S.loadMs = performance.now() - t0;
  }

  function sortedTimes(arr) {
    const out = [];
    for (const v of arr) if (v >= 0) out.push(v);
    return Int32Array.from(out).sort();
  }

  function prepare() {
    const nv = D.vehStart.length, nr = D.reqTime.length;
    // Per vehicle: sorted pickup and drop-off times, and the requests it served.
    const pick = Array.from({ length: nv }, () => []);
    const drop = Array.from({ length: nv }, () => []);
    const reqs = Array.from({ length: nv }, () => []);
    let maxSpan = 0;
    for (let r = 0; r < nr; r++) {
      const v = D.reqVehicle[r];
      if (v >= 0 && D.reqPickup[r] >= 0) {
        pick[v].push(D.reqPickup[r]);
        if (D.reqDropoff[r] >= 0) drop[v].push(D.reqDropoff[r]);
        reqs[v].push(r);
      }
      const end = D.reqPickup[r] >= 0 ? D.reqPickup[r] : D.reqRejected[r];
      maxSpan = Math.max(maxSpan, end >= 0 ? end - D.reqTime[r] : meta.maxWaitMs * 2);
    }
    const byTime = (a, b) => a - b;
    X = {
      pick: pick.map((a) => Int32Array.from(a).sort(byTime)),
      drop: drop.map((a) => Int32Array.from(a).sort(byTime)),
      reqs,
      pickupTimes: sortedTimes(D.reqPickup),
      dropoffTimes: sortedTimes(D.reqDropoff),
      rejectTimes: sortedTimes(D.reqRejected),
      declineTimes: sortedTimes(Array.from(D.reqTime).map((t, i) => (D.reqDeclined[i] ? t : -1))),
      maxSpan,
      // Requests by pickup / drop-off time, for the flashes.
      byPickup: Array.from({ length: nr }, (_, i) => i).filter((i) => D.reqPickup[i] >= 0)
        .sort((a, b) => D.reqPickup[a] - D.reqPickup[b]),
      byDropoff: Array.from({ length: nr }, (_, i) => i).filter((i) => D.reqDropoff[i] >= 0)
        .sort((a, b) => D.reqDropoff[a] - D.reqDropoff[b]),
    };
    X.pickupSorted = Int32Array.from(X.byPickup.map((i) => D.reqPickup[i]));
    X.dropoffSorted = Int32Array.from(X.byDropoff.map((i) => D.reqDropoff[i]));
    // Leg departures, for the per-vehicle binary search.
    const nl = D.legMeta.length;
    X.legDepart = new Int32Array(nl);
    X.legEnd = new Int32Array(nl);
    for (let l = 0; l < nl; l++) {
      X.legDepart[l] = D.legTime[D.legOff[l]];
      X.legEnd[l] = D.legTime[D.legOff[l + 1] - 1];
    }
    let end = meta.fromMs;
    for (let l = 0; l < nl; l++) end = Math.max(end, X.legEnd[l]);
    for (const a of [D.reqDropoff, D.reqRejected]) for (const v of a) end = Math.max(end, v);
    X.endMs = Math.min(meta.toMs, end);
    X.pos = new Float64Array(nv * 2);
    X.status = new Uint8Array(nv); // 0 idle, 1 to pickup, 2 loaded, 3 rebalancing
    X.load = new Uint16Array(nv);
    X.leg = new Int32Array(nv);
    let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    for (let i = 0; i < D.nodeX.length; i++) {
      x0 = Math.min(x0, D.nodeX[i]); x1 = Math.max(x1, D.nodeX[i]);
      y0 = Math.min(y0, D.nodeY[i]); y1 = Math.max(y1, D.nodeY[i]);
    }
    X.bounds = [x0, x1, y0, y1];
  }

  // ---------- state at t ----------
  function vehicleAt(v, t) {
    const load = upper(X.pick[v], t) - upper(X.drop[v], t);
    X.load[v] = load;
    const lo = D.vehLegOff[v], hi = D.vehLegOff[v + 1];
    const last = upper(X.legDepart, t, lo, hi); // legs lo..last departed by t
    let node = D.vehStart[v];
    X.leg[v] = -1;
    if (last > lo) {
      const l = last - 1;
      const a = D.legOff[l], b = D.legOff[l + 1];
      if (t < X.legEnd[l]) {
        const i = upper(D.legTime, t, a, b); // first node reached after t
        const n0 = D.legNode[i - 1], n1 = D.legNode[i];
        const t0 = D.legTime[i - 1], t1 = D.legTime[i];
        const f = t1 > t0 ? (t - t0) / (t1 - t0) : 0;
        X.pos[2 * v] = D.nodeX[n0] + (D.nodeX[n1] - D.nodeX[n0]) * f;
        X.pos[2 * v + 1] = D.nodeY[n0] + (D.nodeY[n1] - D.nodeY[n0]) * f;
        X.leg[v] = l;
        X.status[v] = D.legMeta[l] >= 256 ? 3 : load > 0 ? 2 : 1;
        return;
      }
      node = D.legNode[b - 1];
    }
    X.pos[2 * v] = D.nodeX[node];
    X.pos[2 * v + 1] = D.nodeY[node];
    X.status[v] = load > 0 ? 2 : 0;
  }

  function counts(t) {
    const nv = D.vehStart.length;
    const c = { served: 0, waiting: 0, rejected: 0, declined: 0, onboard: 0, idle: 0, rebalancing: 0, in_service: 0 };
    for (let v = 0; v < nv; v++) {
      vehicleAt(v, t);
      c.onboard += X.load[v];
      const s = X.status[v];
      if (s === 3) c.rebalancing++; else if (s === 0) c.idle++; else c.in_service++;
    }
    c.served = upper(X.dropoffTimes, t);
    c.rejected = upper(X.rejectTimes, t);
    c.declined = upper(X.declineTimes, t);
    // Every request picked up, rejected or declined by t had arrived by t.
    c.waiting = upper(D.reqTime, t) - upper(X.pickupTimes, t) - c.rejected - c.declined;
    return c;
  }

  function epochAt(t) {
    const i = upper(D.epTime, t) - 1;
    return i >= 0 ? i : -1;
  }

  // ---------- view ----------
  function resize() {
    const r = canvas.getBoundingClientRect();
    const dpr = window.devicePixelRatio || 1;
    canvas.width = Math.max(1, Math.round(r.width * dpr));
    canvas.height = Math.max(1, Math.round(r.height * dpr));
    if (!S.view) fit();
    S.dirtyRoads = true;
  }
  function fit() {
    const [x0, x1, y0, y1] = X.bounds;
    const w = canvas.width, h = canvas.height;
    const scale = 0.94 * Math.min(w / Math.max(1, x1 - x0), h / Math.max(1, y1 - y0));
    S.view = { cx: (x0 + x1) / 2, cy: (y0 + y1) / 2, scale };
  }
  const sx = (x) => canvas.width / 2 + (x - S.view.cx) * S.view.scale;
  const sy = (y) => canvas.height / 2 - (y - S.view.cy) * S.view.scale;

  let roadsCanvas = null;
  function drawRoads() {
    if (!roadsCanvas) roadsCanvas = document.createElement("canvas");
    roadsCanvas.width = canvas.width; roadsCanvas.height = canvas.height;
    const g = roadsCanvas.getContext("2d");
    g.fillStyle = PAL.background;
    g.fillRect(0, 0, roadsCanvas.width, roadsCanvas.height);
    g.strokeStyle = PAL.road;
    g.lineWidth = Math.max(0.8, Math.min(2.5, S.view.scale * 3)) * (window.devicePixelRatio || 1);
    g.lineCap = "round";
    g.beginPath();
    const e = D.edges;
    for (let i = 0; i < e.length; i += 2) {
      g.moveTo(sx(D.nodeX[e[i]]), sy(D.nodeY[e[i]]));
      g.lineTo(sx(D.nodeX[e[i + 1]]), sy(D.nodeY[e[i + 1]]));
    }
    g.stroke();
    S.dirtyRoads = false;
  }

  function waitColour(f) {
    f = Math.max(0, Math.min(1, f));
    const [a, b] = f < 0.5 ? [PAL.wait[0], PAL.wait[1]] : [PAL.wait[1], PAL.wait[2]];
    const k = f < 0.5 ? f * 2 : (f - 0.5) * 2;
    const m = (i) => Math.round(a[i] + (b[i] - a[i]) * k);
    return "rgb(" + m(0) + "," + m(1) + "," + m(2) + ")";
  }
  function vehicleColour(v) {
    const s = X.status[v];
    if (s === 3) return PAL.rebalancing;
    if (s === 0) return PAL.idle;
    const load = X.load[v];
    if (load === 0) return PAL.empty;
    const n = PAL.load.length;
    const i = Math.min(n, Math.max(1, Math.ceil((load * n) / Math.max(1, meta.capacity)))) - 1;
    return PAL.load[i];
  }

  function draw() {
    if (S.dirtyRoads) drawRoads();
    ctx.drawImage(roadsCanvas, 0, 0);
    const t = S.t;
    const dpr = window.devicePixelRatio || 1;
    const c = counts(t);
    // Waiting requests at their origins, by time waited.
    const q = Math.max(1.2, Math.min(3.5, 1 + S.view.scale * 5)) * dpr;
    for (let r = Math.max(0, upper(D.reqTime, t - X.maxSpan - 1)); r < D.reqTime.length && D.reqTime[r] <= t; r++) {
      const p = D.reqPickup[r], j = D.reqRejected[r];
      if ((p >= 0 && p <= t) || (j >= 0 && j <= t) || D.reqDeclined[r]) continue;
      ctx.fillStyle = waitColour((t - D.reqTime[r]) / meta.maxWaitMs);
      const n = D.reqOrigin[r];
      ctx.fillRect(sx(D.nodeX[n]) - q, sy(D.nodeY[n]) - q, 2 * q, 2 * q);
    }
    // Pickups and drop-offs of the last 20 s, as fading rings.
    const flash = 20000;
    const ringBase = Math.max(3, Math.min(6, 2 + S.view.scale * 10)) * dpr, ringGrow = ringBase;
    const rings = (sorted, order, nodeOf, colour) => {
      for (let k = upper(sorted, t - flash); k < sorted.length && sorted[k] <= t; k++) {
        const r = order[k], n = nodeOf[r];
        ctx.globalAlpha = 0.8 * (1 - (t - sorted[k]) / flash);
        ctx.strokeStyle = colour;
        ctx.lineWidth = dpr;
        ctx.beginPath();
        ctx.arc(sx(D.nodeX[n]), sy(D.nodeY[n]), ringBase + ringGrow * (t - sorted[k]) / flash, 0, 2 * Math.PI);
        ctx.stroke();
      }
      ctx.globalAlpha = 1;
    };
    rings(X.pickupSorted, X.byPickup, D.reqOrigin, "#1e9e50");
    rings(X.dropoffSorted, X.byDropoff, D.reqDest, "#3478c6");
    // Vehicles: idle first (dimmed), busy on top.
    const nv = D.vehStart.length;
    const rad = Math.max(2, Math.min(6, 1.5 + S.view.scale * 8)) * dpr;
    for (let pass = 0; pass < 2; pass++) {
      for (let v = 0; v < nv; v++) {
        const idle = X.status[v] === 0;
        if ((pass === 0) !== idle) continue;
        const x = sx(X.pos[2 * v]), y = sy(X.pos[2 * v + 1]);
        ctx.globalAlpha = idle ? 0.55 : 1;
        ctx.fillStyle = vehicleColour(v);
        ctx.beginPath();
        ctx.arc(x, y, idle ? rad * 0.75 : rad, 0, 2 * Math.PI);
        ctx.fill();
        if (X.status[v] === 3) {
          ctx.strokeStyle = PAL.rebalancing; ctx.lineWidth = dpr;
          ctx.beginPath(); ctx.arc(x, y, rad + 2.5 * dpr, 0, 2 * Math.PI); ctx.stroke();
        }
      }
    }
    ctx.globalAlpha = 1;
    if (S.selected >= 0) drawSelected(t, rad);
    updatePanel(t, c);
    S.counts = c;
  }

  // ---------- the selected vehicle ----------
  function planAt(v, t) {
    const lo = D.vehPlanOff[v], hi = D.vehPlanOff[v + 1];
    const i = upper(D.planTime, t, lo, hi) - 1;
    if (i < lo) return [];
    const out = [];
    for (let s = D.planOff[i]; s < D.planOff[i + 1]; s++) {
      const raw = D.stopReq[s];
      const drop = raw >= 0x80000000, r = raw & 0x7fffffff;
      const done = drop ? D.reqDropoff[r] : D.reqPickup[r];
      if (done >= 0 && done <= t) continue;
      out.push({ drop, r, node: D.stopNode[s], time: D.stopTime[s] });
    }
    return out;
  }
  function drawSelected(t, rad) {
    const v = S.selected, dpr = window.devicePixelRatio || 1;
    // The path it drives next, up to its last planned stop (or the end of its rebalancing
    // trip): the legs it drove, which follow the plan unless a later dispatch changed it.
    const plan = planAt(v, t);
    let until = t;
    for (const s of plan) until = Math.max(until, s.time);
    if (X.status[v] === 3 && X.leg[v] >= 0) until = Math.max(until, X.legEnd[X.leg[v]]);
    ctx.strokeStyle = "#111"; ctx.lineWidth = 2.5 * dpr; ctx.globalAlpha = 0.75;
    ctx.beginPath();
    ctx.moveTo(sx(X.pos[2 * v]), sy(X.pos[2 * v + 1]));
    for (let l = D.vehLegOff[v]; l < D.vehLegOff[v + 1]; l++) {
      if (X.legEnd[l] <= t) continue;
      if (X.legDepart[l] >= until) break;
      for (let i = D.legOff[l]; i < D.legOff[l + 1]; i++) {
        if (D.legTime[i] <= t) continue;
        if (D.legTime[i] > until) break;
        const n = D.legNode[i];
        ctx.lineTo(sx(D.nodeX[n]), sy(D.nodeY[n]));
      }
    }
    ctx.stroke();
    ctx.globalAlpha = 1;
    for (const s of plan) {
      const x = sx(D.nodeX[s.node]), y = sy(D.nodeY[s.node]);
      ctx.fillStyle = s.drop ? "#3478c6" : "#1e9e50";
      ctx.beginPath(); ctx.arc(x, y, 7 * dpr, 0, 2 * Math.PI); ctx.fill();
      ctx.fillStyle = "#fff"; ctx.font = (9 * dpr) + "px sans-serif";
      ctx.textAlign = "center"; ctx.textBaseline = "middle";
      ctx.fillText(s.drop ? "D" : "P", x, y);
    }
    ctx.strokeStyle = "#111"; ctx.lineWidth = 2 * dpr;
    ctx.beginPath(); ctx.arc(sx(X.pos[2 * v]), sy(X.pos[2 * v + 1]), rad + 4 * dpr, 0, 2 * Math.PI); ctx.stroke();
  }
  function vehicleInfo(t) {
    const box = $("vehicle-info");
    const v = S.selected;
    if (v < 0) { box.hidden = true; return; }
    box.hidden = false;
    const st = ["idle", "driving to a pickup", "carrying passengers", "rebalancing"][X.status[v]];
    let h = "<h2>Vehicle " + v + " · " + st + "</h2>";
    h += "<div>" + X.load[v] + " of " + meta.capacity + " seats taken</div>";
    const aboard = X.reqs[v].filter((r) => D.reqPickup[r] <= t && !(D.reqDropoff[r] >= 0 && D.reqDropoff[r] <= t));
    h += "<b>On board</b>" + (aboard.length ? "<ul>" + aboard.map((r) =>
      "<li>request " + r + ": picked up " + clock(D.reqPickup[r]) + " (asked " + clock(D.reqTime[r]) +
      "), drop-off " + (D.reqDropoff[r] >= 0 ? clock(D.reqDropoff[r]) : "–") + "</li>").join("") + "</ul>" : "<div>nobody</div>");
    const plan = planAt(v, t);
    const pt = D.vehPlanOff[v + 1] > D.vehPlanOff[v] ? upper(D.planTime, t, D.vehPlanOff[v], D.vehPlanOff[v + 1]) - 1 : -1;
    h += "<b>Planned stops</b>" + (pt >= D.vehPlanOff[v] ? " <span style='color:#777'>(dispatch of " + clock(D.planTime[pt]) + ")</span>" : "");
    h += plan.length ? "<ul>" + plan.map((s) => "<li>" + (s.drop ? "drop off " : "pick up ") + "request " + s.r +
      " at node " + s.node + ", planned " + clock(s.time) + "</li>").join("") + "</ul>" : "<div>none</div>";
    if (X.status[v] === 3 && X.leg[v] >= 0) {
      const l = X.leg[v];
      h += "<div>heading to node " + D.legNode[D.legOff[l + 1] - 1] + ", arriving " + clock(X.legEnd[l]) + "</div>";
    }
    box.innerHTML = h;
  }

  // ---------- panel ----------
  function setStat(id, value, text) {
    const el = $("stat-" + id);
    el.dataset.value = String(value);
    el.textContent = text === undefined ? Number(value).toLocaleString("en") : text;
  }
  function updatePanel(t, c) {
    $("clock").textContent = clock(t);
    $("slider").value = String(t);
    for (const k of ["served", "waiting", "rejected", "declined", "in_service", "rebalancing", "idle", "onboard"]) setStat(k, c[k]);
    const nv = D.vehStart.length;
    setStat("occupancy", c.onboard / nv, (c.onboard / nv).toFixed(2) + " per vehicle");
    const e = epochAt(t);
    setStat("pool", e >= 0 ? D.epPool[e] : 0, e >= 0 ? D.epPool[e].toLocaleString("en") : "–");
    setStat("epoch", e >= 0 ? D.epSecs[e] : 0, e >= 0 ? (D.epSecs[e] * 1000).toFixed(0) + " ms at " + clock(D.epTime[e]) : "–");
    vehicleInfo(t);
    document.body.dataset.time = clock(t);
  }

  // ---------- interaction ----------
  function seek(ms, fromHash) {
    S.t = Math.max(meta.fromMs, Math.min(X.endMs, Math.round(ms)));
    if (!fromHash) history.replaceState(null, "", "#t=" + clock(S.t));
    draw();
  }
  function readHash() {
    const m = /[#&]t=([0-9:]+)/.exec(location.hash);
    const ms = m ? parseClock(m[1]) : null;
    if (ms !== null) seek(ms, true);
  }
  function setPlaying(p) {
    S.playing = p && S.t < X.endMs;
    $("play").textContent = S.playing ? "❚❚" : "▶";
    if (!S.playing) history.replaceState(null, "", "#t=" + clock(S.t));
    S.last = performance.now();
    if (S.playing) requestAnimationFrame(tick);
  }
  function tick(now) {
    if (!S.playing) return;
    const dt = Math.min(250, now - S.last);
    S.last = now;
    S.t = Math.min(X.endMs, S.t + dt * S.speed);
    draw();
    S.frames.push(now);
    while (S.frames.length && S.frames[0] < now - 2000) S.frames.shift();
    if (S.t >= X.endMs) setPlaying(false); else requestAnimationFrame(tick);
  }
  function pick(ev) {
    const r = canvas.getBoundingClientRect(), dpr = window.devicePixelRatio || 1;
    const px = (ev.clientX - r.left) * dpr, py = (ev.clientY - r.top) * dpr;
    let best = -1, bd = (12 * dpr) ** 2;
    for (let v = 0; v < D.vehStart.length; v++) {
      const d = (sx(X.pos[2 * v]) - px) ** 2 + (sy(X.pos[2 * v + 1]) - py) ** 2;
      if (d < bd) { bd = d; best = v; }
    }
    S.selected = best;
    draw();
  }
  function wire() {
    const slider = $("slider");
    slider.min = String(meta.fromMs); slider.max = String(X.endMs);
    slider.addEventListener("input", () => seek(+slider.value));
    $("play").addEventListener("click", () => setPlaying(!S.playing));
    $("back").addEventListener("click", () => seek(S.t - 30000));
    $("fwd").addEventListener("click", () => seek(S.t + 30000));
    $("speed").addEventListener("change", (e) => { S.speed = +e.target.value; });
    window.addEventListener("hashchange", readHash);
    window.addEventListener("resize", () => { resize(); draw(); });
    window.addEventListener("keydown", (e) => {
      if (e.target.tagName === "SELECT" || e.target.tagName === "INPUT") return;
      if (e.key === " ") { e.preventDefault(); setPlaying(!S.playing); }
      if (e.key === "ArrowLeft") seek(S.t - 30000);
      if (e.key === "ArrowRight") seek(S.t + 30000);
    });
    let drag = null;
    canvas.addEventListener("mousedown", (e) => { drag = { x: e.clientX, y: e.clientY, moved: false }; });
    window.addEventListener("mousemove", (e) => {
      if (!drag) return;
      const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      if (Math.abs(dx) + Math.abs(dy) > 2) { drag.moved = true; canvas.classList.add("dragging"); }
      if (drag.moved) {
        const dpr = window.devicePixelRatio || 1;
        S.view.cx -= (dx * dpr) / S.view.scale; S.view.cy += (dy * dpr) / S.view.scale;
        drag.x = e.clientX; drag.y = e.clientY; S.dirtyRoads = true; draw();
      }
    });
    window.addEventListener("mouseup", (e) => {
      if (drag && !drag.moved && e.target === canvas) pick(e);
      drag = null; canvas.classList.remove("dragging");
    });
    canvas.addEventListener("wheel", (e) => {
      e.preventDefault();
      const r = canvas.getBoundingClientRect(), dpr = window.devicePixelRatio || 1;
      const px = (e.clientX - r.left) * dpr, py = (e.clientY - r.top) * dpr;
      const wx = S.view.cx + (px - canvas.width / 2) / S.view.scale;
      const wy = S.view.cy - (py - canvas.height / 2) / S.view.scale;
      const k = Math.exp(-e.deltaY * 0.0015);
      S.view.scale *= k;
      S.view.cx = wx - (px - canvas.width / 2) / S.view.scale;
      S.view.cy = wy + (py - canvas.height / 2) / S.view.scale;
      S.dirtyRoads = true; draw();
    }, { passive: false });
  }
  function legend() {
    const dot = (c, label) => "<span class='dot' style='background:" + c + "'></span>" + label;
    const sq = (c, label) => "<span class='sq' style='background:" + c + "'></span>" + label;
    // The loads each occupancy colour stands for (all four when capacity is 4).
    const n = PAL.load.length, cap = Math.max(1, meta.capacity);
    const loads = PAL.load.map((c, i) => {
      const ks = [];
      for (let k = 1; k <= cap; k++) if (Math.min(n, Math.ceil((k * n) / cap)) - 1 === i) ks.push(k);
      return ks.length ? dot(c, ks.length > 1 ? ks[0] + "–" + ks[ks.length - 1] : String(ks[0])) : "";
    }).filter(Boolean);
    $("legend").innerHTML = [dot(PAL.idle, "idle"), dot(PAL.empty, "to pickup"),
      "<span style='margin-left:10px'>on board:</span>" + loads.join(""), dot(PAL.rebalancing, "rebalancing"),
      sq(waitColour(0), "waiting"), sq(waitColour(1), "waited Ω")].join(" ");
  }

  window.addEventListener("error", (e) => S.errors.push(String(e.message)));
  const ready = load().then(() => {
    $("title").textContent = meta.title;
    const net = /^grid/.test(meta.network) ? meta.network : meta.network.split(/[\\/]/).filter(Boolean).pop();
    $("subtitle").textContent = net + " · " + meta.nodes.toLocaleString("en") + " nodes · " +
      meta.requests.toLocaleString("en") + " requests · service rate " + (100 * meta.serviceRate).toFixed(1) + " %";
    legend();
    $("row-declined").hidden = X.declineTimes.length === 0;
    wire();
    resize();
    readHash();
    draw();
    $("loading").classList.add("hidden");
    document.body.dataset.ready = "1";
  }).catch((e) => {
    $("loading").textContent = "Cannot show this replay: " + e;
    S.errors.push(String(e));
    throw e;
  });

  // Hooks for tests and measurements.
  window.ridepool = {
    ready, meta,
    seek: (ms) => seek(ms),
    counts: () => S.counts,
    time: () => S.t,
    errors: () => S.errors.slice(),
    loadMs: () => S.loadMs,
    fps: () => (S.frames.length > 1 ? (1000 * (S.frames.length - 1)) / (S.frames[S.frames.length - 1] - S.frames[0]) : 0),
    play: (speed) => { if (speed) S.speed = speed; setPlaying(true); },
    pause: () => setPlaying(false),
    select: (v) => { S.selected = v; draw(); },
    view: () => ({ ...S.view, width: canvas.width, height: canvas.height, bounds: X.bounds }),
    // Where vehicle v is drawn, in CSS pixels of the page.
    screenPos: (v) => {
      const r = canvas.getBoundingClientRect(), dpr = window.devicePixelRatio || 1;
      return [r.left + sx(X.pos[2 * v]) / dpr, r.top + sy(X.pos[2 * v + 1]) / dpr];
    },
  };
})();
