// The fleet's page: every snapshot the monitor pushes (server-sent events on
// /events) redraws it. Plain DOM and SVG, no library.
"use strict";

const COLOURS = ["#4c78a8", "#f58518", "#54a24b", "#e45756"];

function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k.startsWith("data-")) e.setAttribute(k, v); else e[k] = v;
  }
  for (const c of children) e.append(c);
  return e;
}

function pct(x) { return (100 * x).toFixed(0) + "%"; }

// A stacked bar of shares, with the shares as its tooltip and text.
function shares(values, names) {
  const bar = el("span", { className: "bar", title: names.map((n, i) => `${n} ${pct(values[i])}`).join(", ") });
  values.forEach((v, i) => bar.append(el("span", { style: `width:${100 * v}%;background:${COLOURS[i]}` })));
  return el("span", {}, bar, " " + values.map(pct).join(" · "));
}

// Independent shares (events): one small bar each.
function levels(values, names) {
  return el("span", {}, ...values.map((v, i) => el("span", { title: `${names[i]} ${pct(v)}` },
    el("span", { className: "bar level" }, el("span", { style: `width:${100 * v}%;background:${COLOURS[i]}` })),
    ` ${pct(v)} `)));
}

function state(up) { return el("span", { className: up ? "up" : "down" }, up ? "up" : "down"); }

// names: the snapshot's action_names and event_names, in the shares' order.
function drawRobots(robots, staleAfter, names) {
  const body = document.querySelector("#robots tbody");
  body.replaceChildren(...robots.map(r => el("tr",
    { "data-robot": `${r.site}/${r.robot}`, "data-up": String(r.up), "data-version": String(r.version) },
    el("td", {}, `${r.site}/${r.robot}`),
    el("td", {}, state(r.up)),
    el("td", {}, String(r.steps)),
    el("td", {}, r.steps_per_second.toFixed(1)),
    el("td", {}, String(r.outbox_depth)),
    el("td", { className: "version" }, r.version ? `v${r.version}` : "none yet"),
    el("td", {}, r.epsilon.toFixed(3)),
    el("td", {}, shares(r.action_shares, names.actions)),
    el("td", {}, levels(r.event_shares, names.events)),
  )));
  const windows = [...new Set(robots.map(r => r.window))];
  document.getElementById("window-note").textContent = robots.length
    ? `Shares over each robot's last ${windows.join(" / ")} steps. A robot is down when its liveliness token is gone or its status is over ${staleAfter} s old.`
    : "No robot seen yet.";
}

// A line chart of one or more series of (version, value) in an SVG element.
function lineChart(svg, series) {
  const W = 300, H = 140, L = 44, B = 20, T = 8, R = 8;
  svg.setAttribute("viewBox", `0 0 ${W} ${H}`);
  const points = series.flatMap(s => s.points).filter(p => Number.isFinite(p[1]));
  const ns = "http://www.w3.org/2000/svg";
  const add = (tag, attrs, text) => {
    const e = document.createElementNS(ns, tag);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
    if (text !== undefined) e.textContent = text;
    svg.append(e);
  };
  svg.replaceChildren();
  if (!points.length) { add("text", { x: L, y: H / 2, fill: "#888" }, "no data yet"); return; }
  let [x0, x1] = [Math.min(...points.map(p => p[0])), Math.max(...points.map(p => p[0]))];
  let [y0, y1] = [Math.min(...points.map(p => p[1])), Math.max(...points.map(p => p[1]))];
  if (x1 === x0) x1 = x0 + 1;
  // A flat series (the -0.1 reward of a young Pnet) gets a narrow axis around
  // its value, not one twice as wide as the values a reward can take.
  if (y1 === y0) { const pad = Math.max(0.05 * Math.abs(y0), 0.01); y0 -= pad; y1 += pad; }
  const x = v => L + (W - L - R) * (v - x0) / (x1 - x0);
  const y = v => H - B - (H - B - T) * (v - y0) / (y1 - y0);
  add("line", { x1: L, y1: H - B, x2: W - R, y2: H - B, stroke: "#999" });
  add("line", { x1: L, y1: T, x2: L, y2: H - B, stroke: "#999" });
  add("text", { x: L - 4, y: y(y1) + 4, "text-anchor": "end", "font-size": 10 }, y1.toPrecision(3));
  add("text", { x: L - 4, y: y(y0), "text-anchor": "end", "font-size": 10 }, y0.toPrecision(3));
  add("text", { x: L, y: H - 6, "font-size": 10 }, `v${x0}`);
  add("text", { x: W - R, y: H - 6, "text-anchor": "end", "font-size": 10 }, `v${x1} (weights version)`);
  series.forEach((s, i) => {
    const pts = s.points.filter(p => Number.isFinite(p[1]));
    const line = { fill: "none", stroke: COLOURS[i], "stroke-width": 2, points: pts.map(p => `${x(p[0])},${y(p[1])}`).join(" ") };
    if (s.dashed) line["stroke-dasharray"] = "5 3";
    add("polyline", line);
    pts.forEach(p => add("circle", { cx: x(p[0]), cy: y(p[1]), r: 2.5, fill: COLOURS[i] }));
  });
}

function drawLearner(learner) {
  const s = document.getElementById("learner-state");
  // A learner gone after its last phase finished its run; one gone before died.
  s.className = learner.up || learner.finished ? "up" : "down";
  s.textContent = learner.up ? "up" : learner.finished ? "finished" : "down";
  const eps = learner.episodes;
  const last = eps[eps.length - 1];
  const three = x => (x === null || x === undefined) ? "-" : x.toFixed(3);
  document.getElementById("learner-summary").textContent = last
    ? `${learner.episodes_seen} learning phases seen; newest weights v${last.version} after ${last.transitions} transitions` +
      ` (${last.seconds.toFixed(1)} s, ${last.replay_steps} steps in the replay service); Pnet accuracy` +
      ` ${three(last.pnet_accuracy)}, the majority guess ${three(last.pnet_majority)} on the same transitions`
    : "no learning phase reported yet";
  const of = f => eps.map(e => [e.version, f(e)]);
  // The majority guess (always the most common event triple) beside it: an
  // accuracy at that line has learned nothing the label counts don't give.
  lineChart(document.getElementById("chart-accuracy"),
    [{ points: of(e => e.pnet_accuracy ?? NaN) }, { points: of(e => e.pnet_majority ?? NaN), dashed: true }]);
  lineChart(document.getElementById("chart-loss"), [{ points: of(e => e.pnet_loss ?? NaN) }]);
  lineChart(document.getElementById("chart-reward"), [{ points: of(e => e.mean_reward) }]);
  lineChart(document.getElementById("chart-td"), [0, 1].map(i => ({ points: of(e => e.mean_abs_td_error[i]) })));
  lineChart(document.getElementById("chart-maxq"), [0, 1].map(i => ({ points: of(e => e.mean_max_q[i]) })));
}

function drawReplay(replay) {
  const s = document.getElementById("replay-state");
  s.className = replay.up ? "up" : "down";
  s.textContent = replay.up ? "up" : "down";
  const st = replay.stats;
  const body = document.querySelector("#replay tbody");
  if (!st) { body.replaceChildren(); return; }
  const stored = st.robots.reduce((n, r) => n + r.stored, 0);
  document.getElementById("replay-summary").textContent =
    `shard ${st.shard}: ${stored} steps stored, ${st.in_memory} of ${st.capacity} in memory, ` +
    `${st.sampleable} sampleable, ${st.evicted} evicted; refused ${st.refused} messages ` +
    `(${st.beyond_window} beyond a robot's window) and ${st.refused_requests} sample requests`;
  body.replaceChildren(...st.robots.map(r => el("tr", { "data-replay-robot": `${r.robot.site}/${r.robot.robot}` },
    el("td", {}, `${r.robot.site}/${r.robot.robot}`),
    el("td", {}, String(r.stored)),
    el("td", {}, String(r.duplicates)),
    el("td", {}, String(r.next_expected)),
  )));
}

// Only when the monitor runs with --frames; otherwise no image is on the page.
function drawFrames(snapshot) {
  const section = document.getElementById("frames-section");
  const box = document.getElementById("frames");
  section.hidden = !snapshot.frames;
  if (!snapshot.frames) { box.replaceChildren(); return; }
  const t = Date.now();
  box.replaceChildren(...snapshot.robots.filter(r => r.has_frame).map(r =>
    el("img", { src: `/frames/${r.site}/${r.robot}?t=${t}`, alt: `${r.site}/${r.robot}`, title: `${r.site}/${r.robot}` })));
}

function draw(snapshot) {
  drawRobots(snapshot.robots, snapshot.stale_after_s, { actions: snapshot.action_names, events: snapshot.event_names });
  drawLearner(snapshot.learner);
  drawReplay(snapshot.replay);
  drawFrames(snapshot);
}

const connection = document.getElementById("connection");
const source = new EventSource("/events");
source.addEventListener("fleet", e => {
  draw(JSON.parse(e.data));
  connection.className = "up";
  connection.textContent = "live · updated " + new Date().toLocaleTimeString();
});
source.onerror = () => { connection.className = "down"; connection.textContent = "monitor unreachable, retrying…"; };
