// The page: one CodeMirror 6 editor for the TF files, uPlot charts, the world views, the log.
// Everything it shows arrives on one websocket (/ws): a snapshot, then batches of events from the hub.
import { EditorView, basicSetup, EditorState, Compartment, keymap, indentUnit, python, setDiagnostics, lintGutter,
  forEachDiagnostic } from "/static/vendor/editor.js";

// ---- the token ------------------------------------------------------------------------------------------
// The token URL's token is kept in this tab's sessionStorage, which the browser keeps apart per origin
// (host *and port*, unlike cookies), and dropped from the address bar. Every API call and the websocket carry
// it; the cookie the server set only lets a reload fetch this shell (docs/web.md, security.py).
const TOKEN_KEY = "tf_node_web_token";
const TOKEN = (() => {
  const params = new URLSearchParams(location.search);
  if (params.has("token")) {
    sessionStorage.setItem(TOKEN_KEY, params.get("token"));
    params.delete("token");
    const rest = params.toString();
    history.replaceState(null, "", location.pathname + (rest ? `?${rest}` : "") + location.hash);
  }
  return sessionStorage.getItem(TOKEN_KEY) || "";
})();
const NO_TOKEN = "this tab holds no valid token for this page: open the token URL the web node printed on its " +
  "terminal (also in ROS_HOME/tf_node_web/page-PORT.url)";
const withToken = (path) => `${path}${path.includes("?") ? "&" : "?"}token=${encodeURIComponent(TOKEN)}`;

const MAX_POINTS = 600;
const JUMP_M = 0.3;
const PLOTS = [  // [chart id, title, [series, label, colour]..., the y axis's title]
  ["loss", "loss (EMA)", [["loss", "loss", "#c0392b"]], "loss"],
  ["test_loss", "test loss", [["test_loss", "test loss", "#8e44ad"]], "loss"],
  ["replay_size", "replay fill", [["replay_size", "transitions", "#2471a3"]], "transitions"],
  ["parameter_version", "parameter version", [["parameter_version", "version", "#117a65"]], "version"],
  ["loop", "actor loop (ms)", [["loop_median_ms", "median", "#d35400"], ["loop_p99_ms", "p99", "#7f8c8d"]], "ms"],
  ["updates_per_s", "learner updates/s", [["updates_per_s", "updates/s", "#1e8449"]], "updates/s"],
  ["episode_return", "episode return (RL)", [["episode_return", "return", "#af601a"]], "return"],
  ["success_rate", "success rate (RL)", [["success_rate", "success", "#196f3d"]], "rate"],
];

const state = { files: [], current: null, errors: [], charts: {}, series: {}, path: [], cycle: [],
                status: {}, connected: false, dirty: false, ros: { alive: true, reason: "" }, topLabels: [] };
const $ = (id) => document.getElementById(id);

// ---- editor ---------------------------------------------------------------------------------------------
// The indent unit follows the file (Enter in a 4-space body indents 4 spaces): the step its indented blocks
// use, tabs if it indents with tabs, PEP 8's 4 spaces when it has no indented block.
const indentation = new Compartment();

function indentOf(text) {
  let tabs = 0, spaces = 0, opener = null;
  const steps = new Map();
  for (const line of text.split("\n")) {
    const code = line.trim();
    if (!code || code.startsWith("#")) continue;
    const lead = line.slice(0, line.length - line.trimStart().length);
    if (lead.startsWith("\t")) tabs++; else if (lead) spaces++;
    if (opener !== null && !lead.includes("\t")) {
      const step = lead.length - opener;
      if (step > 0 && step <= 8) steps.set(step, (steps.get(step) || 0) + 1);
    }
    opener = /:\s*(#.*)?$/.test(line) && !lead.includes("\t") ? lead.length : null;
  }
  if (tabs > spaces) return "\t";
  let unit = 4, count = 0;
  for (const [step, n] of steps) if (n > count || (n === count && step === 4)) { unit = step; count = n; }
  return " ".repeat(unit);
}

const view = new EditorView({
  parent: $("editor"),
  state: EditorState.create({ doc: "", extensions: [
    basicSetup, python(), lintGutter(), indentation.of(indentUnit.of("    ")),
    keymap.of([{ key: "Mod-s", preventDefault: true, run: () => { save(); return true; } }]),
    EditorView.updateListener.of((u) => { if (u.docChanged) markDirty(true); }),
  ] }),
});

function markDirty(dirty) {
  state.dirty = dirty;
  $("save-state").textContent = dirty ? "unsaved changes" : "";
}

async function api(path, options = {}) {
  const response = await fetch(path, { credentials: "same-origin", ...options,
    headers: { "content-type": "application/json", authorization: `token ${TOKEN}`, ...(options.headers || {}) } });
  const body = response.headers.get("content-type")?.includes("json") ? await response.json() : await response.text();
  if (response.status === 401) throw new Error(NO_TOKEN);
  if (!response.ok) throw new Error(body.error || body.message || body || response.statusText);
  return body;
}

async function openFile(name) {
  const { text } = await api(`/api/file?name=${encodeURIComponent(name)}`);
  state.current = name;
  view.dispatch({ changes: { from: 0, to: view.state.doc.length, insert: text },
                  effects: indentation.reconfigure(indentUnit.of(indentOf(text))) });
  markDirty(false);
  showErrors();
}

async function save() {
  if (!state.current) return;
  $("save-state").textContent = "saving";
  try {
    await api(`/api/file?name=${encodeURIComponent(state.current)}`,
              { method: "PUT", body: JSON.stringify({ text: view.state.doc.toString() }) });
    markDirty(false);
    $("save-state").textContent = `saved ${new Date().toLocaleTimeString()}: the node reloads it`;
  } catch (error) {
    $("save-state").textContent = `not saved: ${error.message}`;
  }
}

// A tf_node error names a 1-based line (0: unknown, shown on line 1); the marker spans that line.
function showErrors() {
  const doc = view.state.doc;
  const mine = state.errors.filter((e) => e.file === state.current);
  const diagnostics = mine.map((e) => {
    const line = doc.line(Math.min(Math.max(e.line || 1, 1), doc.lines));
    const from = line.from, to = Math.max(line.to, Math.min(line.from + 1, doc.length));
    const where = e.function ? `${e.function}(): ` : "";
    return { from, to, severity: e.severity === "warning" ? "warning" : "error",
             message: `${where}${e.kind} error: ${e.message}` };
  });
  view.dispatch(setDiagnostics(view.state, diagnostics));
  $("error-list").replaceChildren(...state.errors.map((e) => {
    const li = document.createElement("li");
    li.className = "tf-error";
    li.dataset.file = e.file; li.dataset.line = e.line;
    li.textContent = `${e.file}:${e.line || "?"} ${e.function ? e.function + "() " : ""}${e.kind}: ${e.message}`;
    li.onclick = () => e.file === state.current ? goToLine(e.line) : openFile(e.file).then(() => goToLine(e.line));
    return li;
  }));
}

function goToLine(number) {
  const line = view.state.doc.line(Math.min(Math.max(number || 1, 1), view.state.doc.lines));
  view.dispatch({ selection: { anchor: line.from }, scrollIntoView: true });
  view.focus();
}

// ---- plots ---------------------------------------------------------------------------------------------
const CHART_HEIGHT = 150;
const pad = (n) => String(n).padStart(2, "0");
// Time ticks as the clock reads (h:mm:ss), never uPlot's bare ":00 :30" seconds.
const clock = (t) => { const d = new Date(t * 1000); return `${d.getHours()}:${pad(d.getMinutes())}:${pad(d.getSeconds())}`; };
const number = (v) => v == null ? "--" : Math.abs(v) >= 1000 || Number.isInteger(v) ? String(Math.round(v))
  : Math.abs(v) >= 1 ? v.toFixed(2) : v.toPrecision(3);

function chartWidth() {
  // two charts a row (style.css: #plots' grid), each the width of its column
  return Math.max(160, Math.floor(($("plots").clientWidth - 4) / 2) - 2);
}

function makeCharts() {
  const width = chartWidth();
  for (const [id, title, series, unit] of PLOTS) {
    const box = document.createElement("div");
    box.className = "plot"; box.id = `plot-${id}`;
    box.hidden = true;  // shown with its first point: an RL plot stays away in a supervised run
    box.innerHTML = `<h3>${title}</h3>`;
    $("plots").appendChild(box);
    // No cursor (the page redraws several times a second): the legend shows the newest point instead.
    const opts = { width, height: CHART_HEIGHT, legend: { show: true, live: true }, cursor: { show: false },
                   scales: { x: { time: true } },
                   axes: [{ size: 30, space: 70, label: "time (h:mm:ss)", labelSize: 16,
                            values: (u, ticks) => ticks.map(clock) },
                          { size: 48, label: unit, labelSize: 16 }],
                   series: [{ label: "newest at", value: (u, t) => t == null ? "--" : clock(t) },
                            ...series.map(([, label, stroke]) => ({ label, stroke, width: 1.5, spanGaps: true,
                                                                   value: (u, v) => number(v) }))] };
    state.charts[id] = { plot: new uPlot(opts, [[], ...series.map(() => [])], box), series: series.map((s) => s[0]) };
  }
  // A window resize (or the side panel's width changing) resizes the charts to their column.
  new ResizeObserver(() => {
    const w = chartWidth();
    for (const chart of Object.values(state.charts)) {
      if (chart.plot.width !== w) chart.plot.setSize({ width: w, height: CHART_HEIGHT });
    }
  }).observe($("plots"));
}

function redraw(ids) {
  for (const id of ids) {
    const chart = state.charts[id];
    // series of one chart come from one message (actor loop median and p99), so their points line up
    const first = state.series[chart.series[0]] || [[], []];
    if (first[0].length) document.getElementById(`plot-${id}`).hidden = false;
    chart.plot.setData([first[0], ...chart.series.map((s) => (state.series[s] || [[], []])[1])]);
    // the legend shows the newest values (with no cursor, uPlot keeps no legend index of its own: idxs, not idx)
    if (first[0].length) chart.plot.setLegend({ idxs: [0, ...chart.series].map(() => first[0].length - 1) });
  }
}

function chartOf(series) {
  return Object.keys(state.charts).find((id) => state.charts[id].series.includes(series));
}

function addPoint(series, t, v) {
  const s = state.series[series] || (state.series[series] = [[], []]);
  s[0].push(t); s[1].push(v);
  if (s[0].length > MAX_POINTS) { s[0].shift(); s[1].shift(); }
}

// ---- world ----------------------------------------------------------------------------------------------
function drawTopView() {
  const canvas = $("top-view"), g = canvas.getContext("2d");
  const half = 3.5, scale = canvas.width / (2 * half);
  const px = (x) => (x + half) * scale, py = (y) => (half - y) * scale;
  const labels = [];
  const label = (text, x, y, align) => { g.textAlign = align; g.fillText(text, x, y); labels.push(text); };
  g.clearRect(0, 0, canvas.width, canvas.height);
  g.strokeStyle = "#dde"; g.beginPath();
  for (let v = -3; v <= 3; v++) { g.moveTo(px(v), 0); g.lineTo(px(v), canvas.height); g.moveTo(0, py(v)); g.lineTo(canvas.width, py(v)); }
  g.stroke();
  // the scale: the grid lines' coordinates in metres (x along the bottom, y up the left) and a 1 m bar
  g.fillStyle = "#778"; g.font = "10px system-ui, sans-serif";
  for (let v = -3; v <= 3; v++) {
    label(`${v}`, px(v), canvas.height - 3, "center");
    if (v !== -3) label(`${v}`, 3, py(v) + 3, "left");
  }
  label("x (m)", canvas.width - 4, canvas.height - 14, "right");
  label("y (m)", 4, 11, "left");
  const barX = canvas.width - 12 - scale, barY = 16;
  g.strokeStyle = "#334"; g.lineWidth = 2; g.beginPath();
  g.moveTo(barX, barY); g.lineTo(barX + scale, barY);
  g.moveTo(barX, barY - 4); g.lineTo(barX, barY + 4); g.moveTo(barX + scale, barY - 4); g.lineTo(barX + scale, barY + 4);
  g.stroke(); g.lineWidth = 1;
  g.fillStyle = "#334"; label("1 m", barX + scale / 2, barY + 14, "center");
  state.topLabels = labels;
  const polyline = (points, colour, width) => {
    if (points.length < 2) return;
    g.strokeStyle = colour; g.lineWidth = width; g.beginPath();
    // a jump (a respawn, a teleport) starts a new stroke instead of a line across the map
    points.forEach(([x, y], i) => {
      const [lx, ly] = i ? points[i - 1] : [x, y];
      (i && Math.hypot(x - lx, y - ly) < JUMP_M ? g.lineTo(px(x), py(y)) : g.moveTo(px(x), py(y)));
    });
    g.stroke(); g.lineWidth = 1;
  };
  polyline(state.cycle.length ? [...state.cycle, state.cycle[0]] : [], "#27ae60", 2);
  polyline(state.path, "#2c3e50", 1);
  if (state.path.length) {
    const [x, y] = state.path[state.path.length - 1];
    g.fillStyle = "#c0392b"; g.beginPath(); g.arc(px(x), py(y), 4, 0, 2 * Math.PI); g.fill();
  }
}

function setupWorld(world) {
  $("top-view").hidden = !world.top_view;
  state.cycle = world.cycle || [];
  // The camera (and the panel, without a top view) shows from its first frame on: a world that renders no
  // camera (the RL UR10 world) leaves no empty "World" panel behind.
  $("world-panel").hidden = !world.top_view;
  if (world.camera) {
    const img = $("camera");
    const next = () => { img.src = withToken(`/api/camera.jpg?t=${Date.now()}`); };
    img.onload = () => {
      img.hidden = false; $("world-panel").hidden = false;
      setTimeout(next, 200);
    };
    img.onerror = () => setTimeout(next, 1000);  // no frame yet (204)
    next();
  }
}

// ---- status, log ---------------------------------------------------------------------------------------
// The badge: "live" only while the websocket is open *and* the page's ROS side runs; a page whose rospy was
// shut down (its node name taken by another node, rosnode kill) shows frozen data and says so.
function showConnection() {
  const badge = $("connection");
  if (!state.ros.alive) {
    badge.textContent = `ROS side stopped: frozen (${state.ros.reason})`; badge.className = "bad";
  } else if (state.connected) {
    badge.textContent = "live"; badge.className = "ok";
  } else {
    badge.textContent = "disconnected"; badge.className = "bad";
  }
}

function showStatus(s) {
  state.status = s;
  if (!s.phase) return;
  $("status-line").textContent = `${s.phase} | learning: ${s.learning} | version ${s.parameter_version} | ` +
    `steps ${s.actor_steps} | updates ${s.learner_updates} | replay ${s.replay_size}/${s.replay_capacity}` +
    (s.flawed.length ? ` | ${s.flawed.length} flawed` : "");
}

function addLog(line) {
  const log = $("log"), div = document.createElement("div");
  div.className = line.level;
  div.textContent = `[${line.level}] ${line.node}: ${line.text}`;
  log.appendChild(div);
  while (log.childNodes.length > 400) log.removeChild(log.firstChild);
  log.scrollTop = log.scrollHeight;
}

// ---- events ----------------------------------------------------------------------------------------------
function apply(event, touched) {
  switch (event.type) {
    case "snapshot":
      state.series = event.series; Object.keys(state.charts).forEach((id) => touched.add(id));
      state.errors = event.errors; state.path = event.path;
      $("log").replaceChildren(); event.log.forEach(addLog);
      showStatus(event.status); showErrors(); drawTopView();
      state.ros = event.ros || state.ros; showConnection();
      break;
    case "ros": state.ros = event.ros; showConnection(); break;
    case "point": addPoint(event.series, event.t, event.v); touched.add(chartOf(event.series)); break;
    case "errors": state.errors = event.errors; showErrors(); break;
    case "status": showStatus(event.status); break;
    case "log": addLog(event.line); break;
    case "pose": state.path.push(event.p); if (state.path.length > 3000) state.path.shift(); touched.add("top"); break;
  }
}

function connect() {
  const socket = new WebSocket(withToken(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`));
  socket.onopen = () => { state.connected = true; showConnection(); };
  socket.onclose = () => {
    state.connected = false; showConnection();
    setTimeout(connect, 1000);
  };
  socket.onmessage = (message) => {
    const data = JSON.parse(message.data), touched = new Set();
    (data.type === "batch" ? data.events : [data]).forEach((e) => apply(e, touched));
    const charts = [...touched].filter((id) => id && state.charts[id]);
    if (charts.length) redraw(charts);
    if (touched.has("top")) drawTopView();
  };
}

// Checkpoints are named, never a path: a file name in the folder of tf_node's checkpoint_path.
function showCheckpoints(listing) {
  $("checkpoint-name").placeholder = `name.pt (empty: ${listing.default})`;
  $("checkpoint-name").title = `a checkpoint in ${listing.folder}`;
  $("checkpoint-names").replaceChildren(...listing.names.map((name) => new Option(name, name)));
}

async function command(name) {
  const result = $("command-result");
  result.textContent = `${name}...`; result.className = "";
  const checkpoint = name.endsWith("_checkpoint");
  const options = { method: "POST" };
  if (checkpoint) options.body = JSON.stringify({ name: $("checkpoint-name").value.trim() });
  try {
    const response = await api(`/api/command/${name}`, options);
    result.textContent = `${name}: ${response.message}`;
  } catch (error) {
    result.textContent = `${name} failed: ${error.message}`; result.className = "failed";
  }
  if (checkpoint) api("/api/checkpoints").then(showCheckpoints, () => {});
}

async function start() {
  if (!TOKEN) throw new Error(NO_TOKEN);
  const listing = await api("/api/files");
  $("node-name").textContent = listing.node;
  showCheckpoints(listing.checkpoints);
  state.files = listing.files.map((f) => f.name);
  state.errors = listing.errors;
  const select = $("file-select");
  select.replaceChildren(...state.files.map((name) => new Option(name, name)));
  select.onchange = () => {
    if (state.dirty && !confirm("Discard the unsaved changes?")) { select.value = state.current; return; }
    openFile(select.value);
  };
  document.querySelectorAll("[data-command]").forEach((b) => {
    if (!listing.commands.includes(b.dataset.command)) b.hidden = true;
    b.onclick = () => command(b.dataset.command);
  });
  $("save").onclick = save;
  setupWorld(listing.world);
  makeCharts();
  if (state.files.length) await openFile(state.files[0]);
  connect();
}

// For tests and the curious: what the editor shows, read from its own state and DOM.
window.tfPage = {
  ready: false,
  view,
  diagnostics() {
    const out = [];
    forEachDiagnostic(view.state, (d, from) => out.push({ line: view.state.doc.lineAt(from).number, message: d.message }));
    return out;
  },
  markedLines() {  // the lines that carry a rendered error underline
    return [...document.querySelectorAll("#editor .cm-lintRange-error")]
      .map((el) => view.state.doc.lineAt(view.posAtDOM(el)).number);
  },
  points(series) { return (state.series[series] || [[]])[0].length; },
  lastValue(series) { const values = (state.series[series] || [[], []])[1]; return values[values.length - 1]; },
  plottedPoints(chart) { return state.charts[chart].plot.data[0].length; },
  status() { return state.status; },
  connected() { return state.connected; },
  badge() { return $("connection").textContent; },
  indentUnit() { return view.state.facet(indentUnit); },
  topViewLabels() { return state.topLabels; },
  legend(chart) {  // the legend's values as shown, by label
    const out = {};
    state.charts[chart].plot.root.querySelectorAll(".u-legend .u-series").forEach((row) => {
      out[row.querySelector(".u-label")?.textContent ?? ""] = row.querySelector(".u-value")?.textContent ?? "";
    });
    return out;
  },
  axis(chart) {  // the tick labels uPlot last drew, and the axes' titles
    const plot = state.charts[chart].plot;
    return plot.axes.map((a) => ({ label: a.label, ticks: a._values || [] }));
  },
  chartWidth(chart) { return state.charts[chart].plot.width; },
  chartOverflow() {  // charts wider than their box (a resize that did not reach them)
    return Object.keys(state.charts).filter((id) => {
      const box = $(`plot-${id}`);
      return !box.hidden && state.charts[id].plot.root.getBoundingClientRect().width > box.getBoundingClientRect().width + 1;
    });
  },
  setText(text) { view.dispatch({ changes: { from: 0, to: view.state.doc.length, insert: text } }); },
  text() { return view.state.doc.toString(); },
};
start().then(() => { window.tfPage.ready = true; }, (error) => {
  document.body.insertAdjacentHTML("afterbegin", `<p class="fatal">${error.message}</p>`);
});
