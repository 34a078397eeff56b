// The page of tools/aero watch: draws what aero_watch pushes on /ws (one frame ~25 times a
// second: the new plot points, the scoreboard, the plant's new events) with uPlot, and sends
// a select when the operator presses a button. Angles in degrees, voltages in V, time in
// plant seconds.
"use strict";

const HISTORY_S = 10;  // plant seconds shown
// One colour per controller, in the run's order; the applied input is always black.
const COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"];

const state = {
  controllers: [],
  points: null,   // columns: t_s, pitch_ref_deg, ...; commands_v[id].v0 / .v1
  plots: {},
  frames: 0,      // frames received, for the rate shown and for tests
  framesAt: [],   // arrival times of the last frames (ms)
  lastSeq: -1,
};
window.aeroWatch = state;  // the browser test reads the frame count from here

function emptyPoints(ids) {
  const p = { t_s: [], pitch_ref_deg: [], pitch_deg: [], yaw_ref_deg: [], yaw_deg: [], v0_v: [], v1_v: [], commands_v: {} };
  for (const id of ids) p.commands_v[id] = { v0: [], v1: [] };
  return p;
}

function append(points, fresh) {
  for (const key of ["t_s", "pitch_ref_deg", "pitch_deg", "yaw_ref_deg", "yaw_deg", "v0_v", "v1_v"]) {
    points[key].push(...fresh[key]);
  }
  for (const id of Object.keys(points.commands_v)) {
    const c = fresh.commands_v[id];
    if (!c) continue;
    points.commands_v[id].v0.push(...c.v0);
    points.commands_v[id].v1.push(...c.v1);
  }
  // Keep HISTORY_S of plant time.
  const t = points.t_s;
  let drop = 0;
  while (drop < t.length && t[drop] < t[t.length - 1] - HISTORY_S) drop++;
  if (drop > 0) {
    for (const key of ["t_s", "pitch_ref_deg", "pitch_deg", "yaw_ref_deg", "yaw_deg", "v0_v", "v1_v"]) points[key].splice(0, drop);
    for (const c of Object.values(points.commands_v)) { c.v0.splice(0, drop); c.v1.splice(0, drop); }
  }
}

// yRange: fixed [min, max] so a value at the rig's limits is never on the frame's edge
// (pitch stops at ±60°, the gate at ±24 V); null: fitted to the data, with a margin.
function makePlot(el, title, yLabel, series, yRange) {
  // Fitted ranges span at least ±10: a flat zero line stays a line, not a 0..100 frame.
  const y = yRange ? { range: yRange }
    : { range: (u, min, max) => uPlot.rangeNum(Math.min(min, -10), Math.max(max, 10), 0.1, true) };
  const opts = {
    title, width: 640, height: 220,
    scales: { x: { time: false }, y },
    axes: [{ label: "plant time [s]" }, { label: yLabel, space: 20 }],
    series: [{ label: "t [s]" }, ...series],
    legend: { live: false },
  };
  return new uPlot(opts, [[], ...series.map(() => [])], el);
}

function buildPlots(ids) {
  for (const el of ["pitch", "yaw", "voltage0", "voltage1"]) document.getElementById(el).innerHTML = "";
  state.plots.pitch = makePlot(document.getElementById("pitch"), "pitch", "deg",
    [{ label: "command", stroke: "#888", dash: [6, 4] }, { label: "pitch", stroke: "#000", width: 1.5 }], [-65, 65]);
  state.plots.yaw = makePlot(document.getElementById("yaw"), "yaw", "deg",
    [{ label: "command", stroke: "#888", dash: [6, 4] }, { label: "yaw", stroke: "#000", width: 1.5 }]);
  const voltageSeries = [{ label: "applied", stroke: "#000", width: 2 },
    ...ids.map((id, i) => ({ label: id, stroke: COLOURS[i % COLOURS.length], width: 1 }))];
  state.plots.v0 = makePlot(document.getElementById("voltage0"), "pitch motor v0: applied and every controller's command", "V", voltageSeries, [-26, 26]);
  state.plots.v1 = makePlot(document.getElementById("voltage1"), "yaw motor v1: applied and every controller's command", "V", voltageSeries, [-26, 26]);
}

function redraw() {
  const p = state.points;
  if (!p) return;
  state.plots.pitch.setData([p.t_s, p.pitch_ref_deg, p.pitch_deg]);
  state.plots.yaw.setData([p.t_s, p.yaw_ref_deg, p.yaw_deg]);
  state.plots.v0.setData([p.t_s, p.v0_v, ...state.controllers.map((id) => p.commands_v[id].v0)]);
  state.plots.v1.setData([p.t_s, p.v1_v, ...state.controllers.map((id) => p.commands_v[id].v1)]);
}

const fmt = (v, digits) => (v === null || v === undefined ? "n/a" : v.toFixed(digits));

const COLUMNS = ["id", "role", "pi", "rms", "in-charge-periods", "commands", "misses", "failovers"];

// One row per controller, made once: its cells are updated in place, so a select button stays
// the same element under the operator's pointer while frames come.
function boardRow(body, id) {
  let tr = body.querySelector(`tr[data-controller="${id}"]`);
  if (tr) return tr;
  tr = document.createElement("tr");
  tr.dataset.controller = id;
  for (const name of COLUMNS) {
    const td = document.createElement("td");
    td.className = name;
    tr.appendChild(td);
  }
  const td = document.createElement("td");
  const b = document.createElement("button");
  b.textContent = "select";
  b.className = "select";
  b.onclick = () => select(id);
  td.appendChild(b);
  tr.appendChild(td);
  body.appendChild(tr);
  return tr;
}

function drawBoard(frame) {
  const body = document.querySelector("#board tbody");
  for (const c of frame.board) {
    const tr = boardRow(body, c.id);
    tr.className = c.in_charge ? "in-charge" : "";
    const pi = c.in_charge ? fmt(c.pi, 4) : (c.predicted_pi === null ? "n/a" : `(${c.predicted_pi.toFixed(4)})`);
    const values = [c.id, c.in_charge ? "in charge" : "shadow", pi, fmt(c.rms_diff_v, 3),
      c.periods_in_charge, c.commands, c.deadline_misses, c.failovers];
    values.forEach((v, i) => {
      const td = tr.querySelector(`td.${COLUMNS[i]}`);
      if (td.textContent !== String(v)) td.textContent = v;
    });
    // Read-only, or already in charge: nothing to select.
    tr.querySelector("button.select").hidden = !frame.run.operator || c.in_charge;
  }
  const r = frame.run;
  document.getElementById("run").textContent =
    `${r.mode || "waiting for the plant"}, period ${r.k}, t = ${fmt(r.t_s, 2)} s, in charge: ${r.active || "(none: safe output)"}` +
    `, order ${r.order.join(",") || "(none)"}, deadline misses ${r.deadline_misses}, failovers ${r.failovers}`;
  document.getElementById("mode").textContent = r.operator ? "Operator: select buttons go through aero ctl select." : "Read-only (start the watch with --operator to select).";
}

function addEvents(events) {
  const list = document.getElementById("events");
  for (const e of events) {
    const li = document.createElement("li");
    li.textContent = e.text;
    list.insertBefore(li, list.firstChild);
  }
}

let socket = null;
function select(id) {
  // The one chosen in charge, the others of the current order behind it (aero_ctl keeps them).
  document.getElementById("answer").textContent = `select ${id}: waiting for the plant's answer...`;
  socket.send(JSON.stringify({ select: id }));
}

function onFrame(frame) {
  if (frame.type === "select_answer") {
    const el = document.getElementById("answer");
    el.textContent = `select ${frame.order}: ${frame.text}`;
    el.className = frame.exit === 0 ? "good" : "bad";
    return;
  }
  if (frame.type === "hello" || !state.points) {
    state.controllers = frame.controllers;
    state.points = emptyPoints(frame.controllers);
    buildPlots(frame.controllers);
  }
  append(state.points, frame.points);
  state.frames++;
  state.lastSeq = frame.seq;
  const now = performance.now();
  state.framesAt.push(now);
  while (state.framesAt.length > 0 && state.framesAt[0] < now - 2000) state.framesAt.shift();
  document.getElementById("rate").textContent = `${(state.framesAt.length / 2).toFixed(0)} updates/s`;
  drawBoard(frame);
  addEvents(frame.events);
  scheduleRedraw();
}

// The plots are drawn once per animation frame, with whatever has come: a browser short of CPU
// then takes the frames it is sent (cheap) and draws less often, instead of drawing every one
// and falling behind for good (on a loaded machine the page stopped answering at all).
let redrawPending = false;
function scheduleRedraw() {
  if (redrawPending) return;
  redrawPending = true;
  requestAnimationFrame(() => {
    redrawPending = false;
    redraw();
  });
}

function connect() {
  socket = new WebSocket(`ws://${location.host}/ws`);
  const status = document.getElementById("connection");
  socket.onopen = () => { status.textContent = "live"; status.className = "good"; };
  socket.onclose = () => {
    status.textContent = "disconnected (retrying)"; status.className = "bad";
    setTimeout(connect, 1000);
  };
  socket.onmessage = (m) => onFrame(JSON.parse(m.data));
}
connect();
