// The page: one CodeMirror 6 editor for the TF files, uPlot charts, the world views, the log.
// Everything it shows arrives on one websocket (/ws): a snapshot, then batches of events from the hub.
import { EditorView, basicSetup, EditorState, keymap, python, setDiagnostics, lintGutter, forEachDiagnostic }
  from "/static/vendor/editor.js";

const MAX_POINTS = 600;
const JUMP_M = 0.3;
const PLOTS = [  // [chart id, title, [series, label, colour]...]
  ["loss", "loss (EMA)", [["loss", "loss", "#c0392b"]]],
  ["test_loss", "test loss", [["test_loss", "test loss", "#8e44ad"]]],
  ["replay_size", "replay fill", [["replay_size", "transitions", "#2471a3"]]],
  ["parameter_version", "parameter version", [["parameter_version", "version", "#117a65"]]],
  ["loop", "actor loop (ms)", [["loop_median_ms", "median", "#d35400"], ["loop_p99_ms", "p99", "#7f8c8d"]]],
  ["updates_per_s", "learner updates/s", [["updates_per_s", "updates/s", "#1e8449"]]],
  ["episode_return", "episode return (RL)", [["episode_return", "return", "#af601a"]]],
  ["success_rate", "success rate (RL)", [["success_rate", "success", "#196f3d"]]],
];

const state = { files: [], current: null, errors: [], charts: {}, series: {}, path: [], cycle: [],
                status: {}, connected: false, dirty: false };
const $ = (id) => document.getElementById(id);

// ---- editor ---------------------------------------------------------------------------------------------
const view = new EditorView({
  parent: $("editor"),
  state: EditorState.create({ doc: "", extensions: [
    basicSetup, python(), lintGutter(),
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
    headers: { "content-type": "application/json", ...(options.headers || {}) } });
  const body = response.headers.get("content-type")?.includes("json") ? await response.json() : await response.text();
  if (!response.ok) throw new Error(body.error || body.message || body || response.statusText);
  return body;
}

async function openFile(name) {
  const { text } = await api(`/api/file?name=${encodeURIComponent(name)}`);
  state.current = name;
  view.dispatch({ changes: { from: 0, to: view.state.doc.length, insert: text } });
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
function makeCharts() {
  const width = Math.max(220, Math.floor(($("plots").clientWidth - 8) / 2));
  for (const [id, title, series] of PLOTS) {
    const box = document.createElement("div");
    box.className = "plot"; box.id = `plot-${id}`;
    box.hidden = true;  // shown with its first point: an RL plot stays away in a supervised run
    box.innerHTML = `<h3>${title}</h3>`;
    $("plots").appendChild(box);
    const opts = { width, height: 120, legend: { show: series.length > 1 }, cursor: { show: false },
                   scales: { x: { time: true } }, axes: [{ size: 28 }, { size: 48 }],
                   series: [{}, ...series.map(([, label, stroke]) => ({ label, stroke, width: 1.5, spanGaps: true }))] };
    state.charts[id] = { plot: new uPlot(opts, [[], ...series.map(() => [])], box), series: series.map((s) => s[0]) };
  }
}

function redraw(ids) {
  for (const id of ids) {
    const chart = state.charts[id];
    // series of one chart come from one message (actor loop median and p99), so their points line up
    const first = state.series[chart.series[0]] || [[], []];
    if (first[0].length) document.getElementById(`plot-${id}`).hidden = false;
    chart.plot.setData([first[0], ...chart.series.map((s) => (state.series[s] || [[], []])[1])]);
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
  g.clearRect(0, 0, canvas.width, canvas.height);
  g.strokeStyle = "#dde"; g.beginPath();
  for (let v = -3; v <= 3; v++) { g.moveTo(px(v), 0); g.lineTo(px(v), canvas.height); g.moveTo(0, py(v)); g.lineTo(canvas.width, py(v)); }
  g.stroke();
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
    const next = () => { img.src = `/api/camera.jpg?t=${Date.now()}`; };
    img.onload = () => {
      img.hidden = false; $("world-panel").hidden = false;
      setTimeout(next, 200);
    };
    img.onerror = () => setTimeout(next, 1000);  // no frame yet (204)
    next();
  }
}

// ---- status, log ---------------------------------------------------------------------------------------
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
      break;
    case "point": addPoint(event.series, event.t, event.v); touched.add(chartOf(event.series)); break;
    case "errors": state.errors = event.errors; showErrors(); break;
    case "status": showStatus(event.status); break;
    case "log": addLog(event.line); break;
    case "pose": state.path.push(event.p); if (state.path.length > 3000) state.path.shift(); touched.add("top"); break;
  }
}

function connect() {
  const socket = new WebSocket(`ws://${location.host}/ws`);
  socket.onopen = () => { state.connected = true; $("connection").textContent = "live"; $("connection").className = "ok"; };
  socket.onclose = () => {
    state.connected = false; $("connection").textContent = "disconnected"; $("connection").className = "bad";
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

async function command(name) {
  const result = $("command-result");
  result.textContent = `${name}...`; result.className = "";
  const path = name.endsWith("_checkpoint") ? $("checkpoint-path").value : "";
  try {
    const response = await api(`/api/command/${name}`, { method: "POST", body: JSON.stringify({ path }) });
    result.textContent = `${name}: ${response.message}`;
  } catch (error) {
    result.textContent = `${name} failed: ${error.message}`; result.className = "failed";
  }
}

async function start() {
  const listing = await api("/api/files");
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
  setText(text) { view.dispatch({ changes: { from: 0, to: view.state.doc.length, insert: text } }); },
  text() { return view.state.doc.toString(); },
};
start().then(() => { window.tfPage.ready = true; }, (error) => {
  document.body.insertAdjacentHTML("afterbegin", `<p class="fatal">${error.message}</p>`);
});
