// swarmnav replay player: draws a run packed by swarmnav.outputs.replay on a canvas.
// Everything it shows comes from the JSON in #swarmnav-data; it loads nothing from the network.
// Its state is on window.swarmnav, for scripts and tests: the time, the selected drone and where
// each drone was drawn in the last frame (CSS pixels relative to the canvas).
"use strict";
(function () {
  const errors = [];
  window.addEventListener("error", (e) => errors.push(String(e.message || e)));

  const data = JSON.parse(document.getElementById("swarmnav-data").textContent);
  const F = data.frames;
  const N = data.drones.length;

  function decode(b64, Type) {
    const raw = atob(b64);
    const bytes = new Uint8Array(raw.length);
    for (let i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
    return new Type(bytes.buffer);
  }
  const times = decode(data.times, Float64Array);
  const qx = decode(data.x, Uint16Array);
  const qy = decode(data.y, Uint16Array);
  const qheading = decode(data.heading, Uint8Array);
  const qspeed = decode(data.speed, Uint16Array);
  const modes = decode(data.mode, Uint8Array);
  const leaders = decode(data.leader, Uint32Array);
  const Q = data.quantization;
  // recorded beam returns (scenario record_beams): (F, K, B) centimetres, 65535 for none
  const beams = data.beams;
  const beamRanges = beams ? decode(beams.ranges, Uint16Array) : null;
  const beamColumn = new Map(beams ? beams.drones.map((id, j) => [id, j]) : []);
  const column = new Map(data.drones.map((id, i) => [id, i]));
  const tEnd = times[F - 1];
  // trails cover this much simulated time; drawn for runs up to TRAIL_DRONES drones
  const TRAIL_SECONDS = 15;
  const TRAIL_DRONES = 1500;
  const DETAIL_DRONES = 3000; // above this, drones are squares and leader links are off

  const canvas = document.getElementById("view");
  const ctx = canvas.getContext("2d");
  const scrub = document.getElementById("scrub");
  const playButton = document.getElementById("play");
  const speedSelect = document.getElementById("speed");
  const clock = document.getElementById("clock");
  const trailsBox = document.getElementById("trails");
  const linksBox = document.getElementById("links");
  document.getElementById("title").textContent = data.title;
  document.title = "swarmnav replay: " + data.title;

  const state = {
    t: times[0],
    playing: false,
    speed: Number(speedSelect.value),
    selected: null, // drone id
    view: { scale: 1, ox: 0, oy: 0 }, // screen = (ox + x * scale, oy - y * scale), CSS pixels
    drawnX: new Float64Array(N), // where each drone was drawn, CSS pixels (NaN: not drawn)
    drawnY: new Float64Array(N),
    drawnFrame: -1,
    framesDrawn: 0,
  };

  // --- time -------------------------------------------------------------------------------
  function frameAt(t) {
    // the last frame at or before t, and how far t is toward the next
    if (t <= times[0]) return [0, 0];
    if (t >= tEnd) return [F - 1, 0];
    let lo = 0, hi = F - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (times[mid] <= t) lo = mid; else hi = mid;
    }
    const span = times[hi] - times[lo];
    return [lo, span > 0 ? (t - times[lo]) / span : 0];
  }
  function worldX(k, i) { const q = qx[k * N + i]; return q === 65535 ? NaN : Q.x0 + q / Q.scale; }
  function worldY(k, i) { const q = qy[k * N + i]; return q === 65535 ? NaN : Q.y0 + q / Q.scale; }
  function position(i, t) {
    const [k, a] = frameAt(t);
    let x = worldX(k, i), y = worldY(k, i);
    if (a > 0 && k + 1 < F) {
      const x2 = worldX(k + 1, i), y2 = worldY(k + 1, i);
      if (!Number.isNaN(x2) && !Number.isNaN(x)) { x += a * (x2 - x); y += a * (y2 - y); }
    }
    return [x, y];
  }
  function headingRad(k, i) { return (qheading[k * N + i] / 256) * 2 * Math.PI; }

  function setTime(t, keepHash) {
    state.t = Math.min(Math.max(t, times[0]), tEnd);
    scrub.value = String(Math.round((1000 * (state.t - times[0])) / Math.max(1e-9, tEnd - times[0])));
    if (!keepHash) writeHash();
    draw();
  }
  function step(by) {
    pause();
    const [k, a] = frameAt(state.t);
    const target = by > 0 ? Math.min(F - 1, a > 0 ? k + 1 : k + 1) : Math.max(0, a > 0 ? k : k - 1);
    setTime(times[target]);
  }
  function play() {
    if (state.t >= tEnd) state.t = times[0];
    state.playing = true;
    playButton.textContent = "⏸";
    last = performance.now();
    requestAnimationFrame(tick);
  }
  function pause() {
    if (!state.playing) return;
    state.playing = false;
    playButton.textContent = "▶";
    writeHash();
  }
  let last = 0;
  function tick(now) {
    if (!state.playing) return;
    const wall = Math.min(0.25, (now - last) / 1000);
    last = now;
    setTime(state.t + wall * state.speed, true);
    if (state.t >= tEnd) { pause(); return; }
    requestAnimationFrame(tick);
  }

  // --- the URL fragment: #t=SECONDS&drone=K --------------------------------------------------
  function readHash() {
    const params = new URLSearchParams(location.hash.replace(/^#/, ""));
    const t = Number(params.get("t"));
    const drone = Number(params.get("drone"));
    if (params.has("drone") && column.has(drone)) state.selected = drone;
    if (params.has("t") && Number.isFinite(t)) setTime(t, true); else draw();
    showDrone();
  }
  function writeHash() {
    let hash = "#t=" + state.t.toFixed(2);
    if (state.selected !== null) hash += "&drone=" + state.selected;
    if (location.hash !== hash) history.replaceState(null, "", hash);
  }

  // --- the view ---------------------------------------------------------------------------
  function resize() {
    const ratio = window.devicePixelRatio || 1;
    const w = canvas.clientWidth, h = canvas.clientHeight;
    canvas.width = Math.max(1, Math.round(w * ratio));
    canvas.height = Math.max(1, Math.round(h * ratio));
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
  }
  function fit() {
    const [W, H] = data.arena;
    const w = canvas.clientWidth, h = canvas.clientHeight;
    const pad = 16;
    const scale = Math.min((w - 2 * pad) / W, (h - 2 * pad) / H);
    state.view = { scale, ox: (w - W * scale) / 2, oy: (h + H * scale) / 2 };
    draw();
  }
  function toScreen(x, y) { const v = state.view; return [v.ox + x * v.scale, v.oy - y * v.scale]; }
  function toWorld(px, py) { const v = state.view; return [(px - v.ox) / v.scale, (v.oy - py) / v.scale]; }

  const obstaclePath = new Path2D();
  for (const [cx, cy, r] of data.world.circles) {
    obstaclePath.moveTo(cx + r, cy);
    obstaclePath.arc(cx, cy, r, 0, 2 * Math.PI);
  }
  for (const poly of data.world.polygons) {
    poly.forEach(([x, y], j) => (j === 0 ? obstaclePath.moveTo(x, y) : obstaclePath.lineTo(x, y)));
    obstaclePath.closePath();
  }

  function withWorld(fn) {
    const v = state.view, ratio = window.devicePixelRatio || 1;
    ctx.save();
    ctx.setTransform(ratio * v.scale, 0, 0, -ratio * v.scale, ratio * v.ox, ratio * v.oy);
    fn(v.scale);
    ctx.restore();
  }

  function draw() {
    const w = canvas.clientWidth, h = canvas.clientHeight;
    ctx.clearRect(0, 0, w, h);
    const [k, a] = frameAt(state.t);
    withWorld((scale) => {
      ctx.lineWidth = 1 / scale;
      ctx.strokeStyle = "#90a4ae";
      ctx.strokeRect(0, 0, data.arena[0], data.arena[1]);
      ctx.fillStyle = "#9e9e9e";
      ctx.fill(obstaclePath);
      ctx.strokeStyle = "#2e7d32";
      ctx.setLineDash([6 / scale, 4 / scale]);
      for (const [dx, dy] of data.world.destinations) {
        ctx.beginPath();
        ctx.arc(dx, dy, data.arrival_radius, 0, 2 * Math.PI);
        ctx.stroke();
      }
      ctx.setLineDash([]);
    });
    const v = state.view;
    const X = state.drawnX, Y = state.drawnY;
    for (let i = 0; i < N; i++) {
      const [x, y] = position(i, state.t);
      X[i] = v.ox + x * v.scale;
      Y[i] = v.oy - y * v.scale;
    }
    if (trailsBox.checked && N <= TRAIL_DRONES) drawTrails(k);
    if (linksBox.checked && N <= DETAIL_DRONES) drawLinks(k);
    if (state.selected !== null) drawSensor(k);
    drawDrones(k);
    state.drawnFrame = k + a;
    state.framesDrawn++;
    clock.textContent = "t = " + state.t.toFixed(1) + " s / " + tEnd.toFixed(1) + " s";
    if (state.selected !== null) showDrone();
  }

  function drawTrails(k) {
    const v = state.view;
    let first = k;
    while (first > 0 && times[k] - times[first - 1] <= TRAIL_SECONDS) first--;
    if (first >= k) return;
    const parts = 3; // older parts fainter
    const per = Math.max(1, Math.ceil((k - first) / parts));
    ctx.lineWidth = 1;
    for (let p = 0; p < parts; p++) {
      const a0 = first + p * per, a1 = Math.min(k, a0 + per);
      if (a0 >= a1) continue;
      ctx.globalAlpha = 0.15 + 0.25 * p;
      for (let i = 0; i < N; i++) {
        ctx.strokeStyle = data.mode_colours[modes[a1 * N + i]];
        ctx.beginPath();
        let open = false;
        for (let f = a0; f <= a1; f++) {
          const x = worldX(f, i);
          if (Number.isNaN(x)) { open = false; continue; }
          const px = v.ox + x * v.scale, py = v.oy - worldY(f, i) * v.scale;
          if (open) ctx.lineTo(px, py); else { ctx.moveTo(px, py); open = true; }
        }
        ctx.stroke();
      }
    }
    ctx.globalAlpha = 1;
  }

  function drawLinks(k) {
    ctx.strokeStyle = "rgba(38, 50, 56, 0.35)";
    ctx.lineWidth = 1;
    ctx.beginPath();
    for (let i = 0; i < N; i++) {
      const lead = leaders[k * N + i];
      if (lead === data.drones[i] || !column.has(lead)) continue;
      const j = column.get(lead);
      if (Number.isNaN(state.drawnX[i]) || Number.isNaN(state.drawnX[j])) continue;
      ctx.moveTo(state.drawnX[i], state.drawnY[i]);
      ctx.lineTo(state.drawnX[j], state.drawnY[j]);
    }
    ctx.stroke();
    if (data.places) drawSlots(k);
  }

  // each follower's place in the shape, from the drone it follows: a small cross
  function drawSlots(k) {
    const s = state.view.scale, size = 3;
    ctx.strokeStyle = "rgba(38, 50, 56, 0.7)";
    ctx.beginPath();
    for (let i = 0; i < N; i++) {
      const lead = leaders[k * N + i];
      if (lead === data.drones[i] || !column.has(lead)) continue;
      const j = column.get(lead);
      if (Number.isNaN(state.drawnX[j])) continue;
      const f = data.places[i][0] - data.places[j][0], l = data.places[i][1] - data.places[j][1];
      const th = headingRad(k, j), c = Math.cos(th), sn = Math.sin(th);
      const px = state.drawnX[j] + (f * c - l * sn) * s, py = state.drawnY[j] - (f * sn + l * c) * s;
      ctx.moveTo(px - size, py - size); ctx.lineTo(px + size, py + size);
      ctx.moveTo(px - size, py + size); ctx.lineTo(px + size, py - size);
    }
    ctx.stroke();
  }

  function drawDrones(k) {
    const X = state.drawnX, Y = state.drawnY;
    if (N > DETAIL_DRONES) {
      // one fill per mode: squares of 2-3 px
      const size = Math.max(2, Math.min(4, data.drone_width * state.view.scale));
      for (let m = 0; m < data.modes.length; m++) {
        ctx.fillStyle = data.mode_colours[m];
        ctx.beginPath();
        for (let i = 0; i < N; i++) {
          if (modes[k * N + i] !== m || Number.isNaN(X[i])) continue;
          ctx.rect(X[i] - size / 2, Y[i] - size / 2, size, size);
        }
        ctx.fill();
      }
      return;
    }
    const r = Math.max(5, Math.min(14, data.drone_width * state.view.scale * 2));
    for (let i = 0; i < N; i++) {
      if (Number.isNaN(X[i])) continue;
      const th = headingRad(k, i);
      const c = Math.cos(th), s = -Math.sin(th); // screen y points down
      ctx.fillStyle = data.mode_colours[modes[k * N + i]];
      ctx.beginPath();
      ctx.moveTo(X[i] + c * r, Y[i] + s * r);
      ctx.lineTo(X[i] - c * r * 0.6 - s * r * 0.55, Y[i] - s * r * 0.6 + c * r * 0.55);
      ctx.lineTo(X[i] - c * r * 0.6 + s * r * 0.55, Y[i] - s * r * 0.6 - c * r * 0.55);
      ctx.closePath();
      ctx.fill();
      ctx.fillRect(X[i] - 1.5, Y[i] - 1.5, 3, 3); // the drone's own position, solid under the marker
      if (data.drones[i] === state.selected) {
        ctx.strokeStyle = "#000";
        ctx.lineWidth = 2;
        ctx.beginPath();
        ctx.arc(X[i], Y[i], r + 4, 0, 2 * Math.PI);
        ctx.stroke();
      }
    }
  }

  function drawSensor(k) {
    const i = column.get(state.selected);
    if (Number.isNaN(state.drawnX[i])) return;
    const range = data.sensor.range * state.view.scale;
    const th = headingRad(k, i), half = (data.sensor.fov / 2) * (Math.PI / 180);
    ctx.fillStyle = "rgba(255, 193, 7, 0.15)";
    ctx.strokeStyle = "rgba(255, 160, 0, 0.8)";
    ctx.lineWidth = 1;
    ctx.beginPath();
    ctx.moveTo(state.drawnX[i], state.drawnY[i]);
    ctx.arc(state.drawnX[i], state.drawnY[i], range, -th - half, -th + half);
    ctx.closePath();
    ctx.fill();
    ctx.stroke();
    if (!beamColumn.has(state.selected)) return;
    // the beams as they were recorded: a line to each return, a dot where it hit
    const B = beams.angles.length, K = beams.drones.length, j = beamColumn.get(state.selected);
    const x0 = state.drawnX[i], y0 = state.drawnY[i];
    for (let b = 0; b < B; b++) {
      const q = beamRanges[(k * K + j) * B + b];
      const a = th + beams.angles[b];
      const r = (q === 65535 ? data.sensor.range : q / 100) * state.view.scale;
      const x1 = x0 + Math.cos(a) * r, y1 = y0 - Math.sin(a) * r;
      ctx.strokeStyle = q === 65535 ? "rgba(120, 144, 156, 0.25)" : "rgba(211, 47, 47, 0.7)";
      ctx.beginPath();
      ctx.moveTo(x0, y0);
      ctx.lineTo(x1, y1);
      ctx.stroke();
      if (q !== 65535) {
        ctx.fillStyle = "#d32f2f";
        ctx.fillRect(x1 - 2, y1 - 2, 4, 4);
      }
    }
  }
  function beamReturns(id, k) {
    // the recorded returns of drone id at frame k, in metres (null: no return), or null
    if (!beamColumn.has(id)) return null;
    const B = beams.angles.length, K = beams.drones.length, j = beamColumn.get(id);
    return Array.from(beamRanges.subarray((k * K + j) * B, (k * K + j + 1) * B), (q) => (q === 65535 ? null : q / 100));
  }

  // --- the panel ----------------------------------------------------------------------------
  function showDrone() {
    const box = document.getElementById("drone-info");
    if (state.selected === null) {
      box.innerHTML = '<h2>Drone</h2><p class="hint">Click a drone to follow it.</p>';
      return;
    }
    const i = column.get(state.selected);
    const [k] = frameAt(state.t);
    const lead = leaders[k * N + i];
    const [x, y] = position(i, state.t);
    let distance = "—";
    if (lead !== state.selected && column.has(lead)) {
      const [lx, ly] = position(column.get(lead), state.t);
      distance = Math.hypot(x - lx, y - ly).toFixed(2) + " m";
    }
    const rows = [
      ["drone", String(state.selected)],
      ["mode", data.modes[modes[k * N + i]]],
      ["speed", (qspeed[k * N + i] / 100).toFixed(2) + " m/s"],
      ["follows", lead === state.selected ? "itself" : String(lead)],
      ["to leader", distance],
      ["position", Number.isNaN(x) ? "—" : x.toFixed(1) + ", " + y.toFixed(1) + " m"],
    ];
    const returns = beamReturns(state.selected, k);
    if (returns) {
      const hits = returns.filter((r) => r !== null);
      rows.push(["beams", hits.length + " of " + returns.length + " return"]);
      rows.push(["nearest", hits.length ? Math.min(...hits).toFixed(2) + " m" : "—"]);
    } else {
      rows.push(["beams", "not recorded"]);
    }
    box.innerHTML = "<h2>Drone</h2><dl>" + rows.map(([a, b]) => `<dt>${a}</dt><dd data-key="${a}">${b}</dd>`).join("") +
      "</dl>";
  }
  function buildLegend() {
    const present = new Set(modes);
    document.getElementById("mode-list").innerHTML = data.modes
      .map((m, j) => (present.has(j) ? `<li><span class="swatch" style="background:${data.mode_colours[j]}"></span>${m}</li>` : ""))
      .join("");
    const keys = ["status", "steps", "arrived", "all_arrived", "time_to_destination_s", "obstacle_collisions",
      "drone_collisions", "formation_kept_fraction"];
    document.getElementById("metrics").innerHTML = keys
      .filter((key) => key in data.metrics)
      .map((key) => {
        const value = data.metrics[key];
        const text = typeof value === "number" && !Number.isInteger(value) ? value.toFixed(3) : String(value);
        return `<dt>${key.replace(/_/g, " ")}</dt><dd>${text}</dd>`;
      })
      .join("");
  }
  const EVENT_COLOURS = {
    obstacle_collision: "#d32f2f", drone_collision: "#c2185b", fault: "#6a1b9a", fault_end: "#8e24aa",
    leader: "#0277bd", arrival: "#2e7d32",
  };
  function buildMarks() {
    const box = document.getElementById("marks");
    const span = Math.max(1e-9, tEnd - times[0]);
    data.events.forEach((e, j) => {
      const mark = document.createElement("button");
      mark.className = "mark";
      mark.dataset.index = String(j);
      mark.style.left = (100 * (e.t - times[0])) / span + "%";
      mark.style.background = EVENT_COLOURS[e.event] || "#455a64";
      mark.title = `${e.event} · drone ${e.drone} · t = ${e.t.toFixed(2)} s`;
      mark.addEventListener("click", () => jumpTo(e));
      box.appendChild(mark);
    });
  }
  function jumpTo(e) {
    pause();
    if (column.has(e.drone)) state.selected = e.drone;
    setTime(e.t);
    showDrone();
  }
  function select(id) {
    state.selected = id !== null && column.has(id) ? id : null;
    writeHash();
    draw();
    showDrone();
  }

  // --- input --------------------------------------------------------------------------------
  let drag = null;
  canvas.addEventListener("pointerdown", (e) => {
    drag = { x: e.offsetX, y: e.offsetY, ox: state.view.ox, oy: state.view.oy, moved: false };
    canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener("pointermove", (e) => {
    if (!drag) return;
    const dx = e.offsetX - drag.x, dy = e.offsetY - drag.y;
    if (Math.abs(dx) + Math.abs(dy) > 3) drag.moved = true;
    if (drag.moved) {
      canvas.classList.add("dragging");
      state.view.ox = drag.ox + dx;
      state.view.oy = drag.oy + dy;
      draw();
    }
  });
  canvas.addEventListener("pointerup", (e) => {
    canvas.classList.remove("dragging");
    if (drag && !drag.moved) select(nearestDrone(e.offsetX, e.offsetY, 12));
    drag = null;
  });
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    const factor = Math.exp(-e.deltaY * 0.0015);
    const [wx, wy] = toWorld(e.offsetX, e.offsetY);
    state.view.scale *= factor;
    state.view.ox = e.offsetX - wx * state.view.scale;
    state.view.oy = e.offsetY + wy * state.view.scale;
    draw();
  }, { passive: false });
  function nearestDrone(px, py, within) {
    let best = null, bestD = within * within;
    for (let i = 0; i < N; i++) {
      const dx = state.drawnX[i] - px, dy = state.drawnY[i] - py;
      const d = dx * dx + dy * dy;
      if (d <= bestD) { bestD = d; best = data.drones[i]; }
    }
    return best;
  }
  playButton.addEventListener("click", () => (state.playing ? pause() : play()));
  document.getElementById("back").addEventListener("click", () => step(-1));
  document.getElementById("forward").addEventListener("click", () => step(1));
  document.getElementById("fit").addEventListener("click", fit);
  speedSelect.addEventListener("change", () => { state.speed = Number(speedSelect.value); });
  scrub.addEventListener("input", () => {
    pause();
    setTime(times[0] + (Number(scrub.value) / 1000) * (tEnd - times[0]));
  });
  trailsBox.addEventListener("change", draw);
  linksBox.addEventListener("change", draw);
  window.addEventListener("keydown", (e) => {
    if (e.target instanceof HTMLSelectElement || e.target instanceof HTMLInputElement && e.target.type === "range") return;
    if (e.key === " ") { e.preventDefault(); state.playing ? pause() : play(); }
    else if (e.key === "ArrowRight") step(1);
    else if (e.key === "ArrowLeft") step(-1);
    else if (e.key === "f") fit();
  });
  window.addEventListener("resize", () => { resize(); fit(); });
  window.addEventListener("hashchange", readHash);

  window.swarmnav = {
    data: { frames: F, drones: data.drones, times, title: data.title },
    state,
    errors,
    frameAt,
    position: (id, t) => position(column.get(id), t === undefined ? state.t : t),
    toScreen,
    drawnAt: (id) => [state.drawnX[column.get(id)], state.drawnY[column.get(id)]],
    beamReturns: (id) => beamReturns(id, frameAt(state.t)[0]),
    setTime: (t) => { pause(); setTime(t); },
    play,
    pause,
    step,
    select,
    fit,
    ready: false,
  };

  resize();
  buildLegend();
  buildMarks();
  fit();
  readHash();
  window.swarmnav.ready = true;
})();
