// bondsim edit: the page. ES modules bundled by esbuild (editor/build.mjs) and SVG; the
// server does all modelling work.
import { call } from "./api.js";
import { History } from "./history.js";
import { plot, csv } from "./plot.js";
import { BLOCKS, SENSORS, NUMBERED, HINTS, entryOf, paletteEntries } from "./kinds.js";
import { linearText, linearMath } from "./linear.js";
import { fromServer } from "./math.js";
import { MATRIX_KEYS, readMatrix, writeMatrix } from "./matrix.js";

const NS = "http://www.w3.org/2000/svg";
// the palette until the server names its kinds (bondsim.bondgraph.elements.KINDS)
const KINDS = ["Se", "Sf", "MSe", "MSf", "R", "C", "I", "TF", "GY", "MTF", "MGY", "0", "1",
  "De", "Df", "Dq", "Dp", "Ce", "Re", "IC", "RS", "Valve", "Gain", "Sum", "Integrator",
  "TransferFunction", "PID", "Limit"];
const $ = (id) => document.getElementById(id);

const state = {
  doc: emptyDocument(),
  analysis: null,
  result: null,
  saved: null,
  selection: null, // {type: "element", name} or {type: "bond", index}
  tool: "select",
  armed: null, // a kind from the palette, placed by the next click on the canvas
  view: { x: 0, y: 0, scale: 1 },
  version: 0,
  analysed: 0, // the version whose equations are shown
  stroked: 0, // the version whose causal strokes are drawn
  editedAt: 0, // performance.now() of the last edit
  timings: [], // [{version, strokes, equations}] milliseconds from edit to drawn
  linear: null,
};
const history = new History();
window.bondsimEditor = state; // for scripts and the end-to-end tests
state.csv = csv;
state.open = (text, form) => open(text, form);

function emptyDocument() {
  return { name: "untitled", elements: [], bonds: [], extra: "", parameters: {}, initial: {},
    inputs: {}, outputs: {}, units: {}, simulation: {} };
}

// A model file that is not a bond graph (an equation or component model) is a text document:
// no drawing, its file text edited in a text box, the same equations, simulation and files.
const isText = () => state.doc.kind === "equations" || state.doc.kind === "components";

function views() {
  const text = isText();
  $("canvas").style.display = text ? "none" : "";
  $("text-view").hidden = !text;
  $("palette").style.visibility = text ? "hidden" : "";
  $("model-section").hidden = text;
  for (const id of ["export-bonds", "export-svg", "undo", "redo", "tool-select", "tool-bond", "fit", "group"]) {
    $(id).disabled = text && !["undo", "redo"].includes(id);
  }
  if (!text) return;
  $("text-note").textContent = state.doc.note || "This model is not a bond graph: it is edited as its file text.";
  if (document.activeElement !== $("model-text")) $("model-text").value = state.doc.text || "";
}

function applyText() {
  const text = $("model-text").value;
  if (!isText() || text === state.doc.text) return;
  edit((doc) => { doc.text = text; });
}

function svgEl(name, attrs, parent) {
  const node = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (parent) parent.appendChild(node);
  return node;
}

function status(text) { $("status").textContent = text; }

// ---- geometry -------------------------------------------------------------------------
const label = (e) => (e.kind === "input" ? `input ${e.name}` : `${e.kind}:${e.name}${e.size ? `[${e.size}]` : ""}`);
const selectedBond = (i) => state.selection && state.selection.type === "bond" && state.selection.index === i;
const boxOf = (e) => ({ w: 8.5 * label(e).length + 16, h: 26 });
const byName = (name) => state.doc.elements.find((e) => e.name === name);

function clip(from, to, e) {
  const { w, h } = boxOf(e);
  const dx = to.x - from.x, dy = to.y - from.y;
  if (!dx && !dy) return { x: from.x, y: from.y };
  const s = Math.min(dx ? (w / 2 + 3) / Math.abs(dx) : Infinity, dy ? (h / 2 + 3) / Math.abs(dy) : Infinity);
  return { x: from.x + dx * s, y: from.y + dy * s };
}

function toModel(event) {
  const rect = $("canvas").getBoundingClientRect();
  const { x, y, scale } = state.view;
  return { x: (event.clientX - rect.left - x) / scale, y: (event.clientY - rect.top - y) / scale };
}

// ---- editing --------------------------------------------------------------------------
function edit(change) {
  history.push(state.doc);
  change(state.doc);
  changed();
}

function changed() {
  state.version += 1;
  state.editedAt = performance.now();
  render();
  analyseSoon();
}

function freshName(kind) {
  const base = kind === "0" || kind === "1" ? `j${kind}_` : kind === "input" ? "u" : kind;
  for (let i = 1; ; i += 1) if (!byName(`${base}${i}`)) return `${base}${i}`;
}

function place(entry, at) {
  const [kind, field] = entry.split(" ");
  const name = freshName(kind);
  const element = { name, kind, values: "", x: Math.round(at.x), y: Math.round(at.y) };
  if (field) element.field = true;
  edit((doc) => doc.elements.push(element));
  select({ type: "element", name });
}

// the submodels a document defines: name -> its port names, from `submodel NAME(a, b)`
function submodels() {
  const out = {};
  for (const m of (state.doc.submodels || "").matchAll(/^\s*submodel\s+(\w+)\s*\(([^)]*)\)/gm)) {
    out[m[1]] = m[2].split(",").map((p) => p.trim()).filter(Boolean);
  }
  return out;
}
const isInstance = (e) => e && e.kind in submodels();
const isBlock = (e) => e && BLOCKS.has(e.kind);
const TWO_PORTS = new Set(["TF", "GY", "MTF", "MGY"]);
const isSensor = (e) => e && SENSORS.has(e.kind);
// a field (C, I, R with numbered ports, or an IC): its bonds name their port
const isField = (e) => e && !isInstance(e) && (e.field || NUMBERED.has(e.kind) || state.doc.bonds.some(
  (b) => !b.link && ((b.tail === e.name && b.tail_port) || (b.head === e.name && b.head_port))));

function nextPort(name) {
  const used = new Set(state.doc.bonds.flatMap((b) => [b.tail === name ? b.tail_port : null,
    b.head === name ? b.head_port : null]).filter(Boolean));
  const e = byName(name);
  if (isInstance(e)) { // the first free port of the submodel, by name
    const ports = submodels()[e.kind];
    return ports.find((p) => !used.has(p)) || ports[0] || null;
  }
  for (let port = 1; ; port += 1) if (!used.has(port)) return port;
}

// Drag from one element to another: a signal link when a block or a sensor's output takes
// part (a ~> b), otherwise a power bond; a bond to a field takes the next free port number.
function connect(tail, head) {
  if (tail === head) return;
  const t = byName(tail), h = byName(head);
  if (isBlock(t) || isBlock(h) || isSensor(t) || t.kind === "input") {
    if (state.doc.bonds.some((b) => b.link && b.tail === tail && b.head === head)) return;
    edit((doc) => doc.bonds.push({ tail, head, link: true }));
    return;
  }
  const tailPort = isField(t) || isInstance(t) ? nextPort(tail) : null;
  const headPort = isField(h) || isInstance(h) ? nextPort(head) : null;
  edit((doc) => doc.bonds.push({ tail, head, tail_port: tailPort, head_port: headPort, causality: null }));
}

function reverse(index) {
  if (state.doc.bonds[index].link) return; // a signal runs one way
  edit((doc) => {
    const b = doc.bonds[index];
    [b.tail, b.head, b.tail_port, b.head_port] = [b.head, b.tail, b.head_port, b.tail_port];
    if (b.causality) b.causality = b.causality === "head" ? "tail" : "head";
  });
}

function removeSelection() {
  const sel = state.selection;
  if (!sel) return;
  edit((doc) => {
    if (sel.type === "element" || sel.type === "elements") {
      const gone = new Set(sel.type === "element" ? [sel.name] : sel.names);
      doc.elements = doc.elements.filter((e) => !gone.has(e.name));
      doc.bonds = doc.bonds.filter((b) => !gone.has(b.tail) && !gone.has(b.head));
    } else {
      doc.bonds.splice(sel.index, 1);
    }
  });
  select(null);
}

function rename(oldName, newName) {
  if (newName === oldName) return;
  if (!/^[A-Za-z_]\w*$/.test(newName)) { status(`"${newName}" is not a name`); return; }
  if (byName(newName)) { status(`an element is already named ${newName}`); return; }
  edit((doc) => {
    byName(oldName).name = newName;
    for (const e of doc.elements) { // values naming the element follow it (a ~> link's target)
      if (e.values) e.values = e.values.replace(new RegExp(`\\b${oldName}\\b`, "g"), newName);
    }
    for (const b of doc.bonds) {
      if (b.tail === oldName) b.tail = newName;
      if (b.head === oldName) b.head = newName;
    }
    for (const table of ["parameters", "inputs"]) {
      const values = doc[table] || {};
      if (oldName in values) { values[newName] = values[oldName]; delete values[oldName]; }
    }
  });
  select({ type: "element", name: newName });
}

function isSelected(name) {
  const sel = state.selection;
  return Boolean(sel && ((sel.type === "element" && sel.name === name)
    || (sel.type === "elements" && sel.names.includes(name))));
}

// Ctrl-click adds an element to the selection, or takes it out
function toggle(name) {
  const sel = state.selection;
  const names = sel && sel.type === "element" ? [sel.name] : sel && sel.type === "elements" ? [...sel.names] : [];
  const at = names.indexOf(name);
  if (at >= 0) names.splice(at, 1); else names.push(name);
  select(names.length === 1 ? { type: "element", name: names[0] } : names.length ? { type: "elements", names } : null);
}

async function groupSelection() {
  const sel = state.selection;
  const names = sel && sel.type === "elements" ? sel.names : sel && sel.type === "element" ? [sel.name] : [];
  if (!names.length) { status("select the elements to group (Ctrl-click adds one)"); return; }
  let n = 1;
  while (`Sub${n}` in submodels()) n += 1;
  const model = window.prompt("Name of the new submodel:", `Sub${n}`);
  if (!model) return;
  let instance = model.toLowerCase() + "1";
  for (let i = 2; byName(instance); i += 1) instance = model.toLowerCase() + i;
  try {
    const out = await call("group", { document: state.doc, elements: names, model, instance });
    history.push(state.doc);
    state.doc = out.document;
    select({ type: "element", name: instance });
    changed();
    status(`grouped ${names.length} elements into ${model}:${instance}`);
  } catch (error) {
    status(`not grouped: ${error.message}`);
    $("error-box").hidden = false;
    $("error-box").textContent = error.message;
  }
}

function select(selection) {
  state.selection = selection;
  render();
  panels();
}

// ---- drawing --------------------------------------------------------------------------
function render() {
  views();
  if (isText()) return;
  const { x, y, scale } = state.view;
  $("view").setAttribute("transform", `translate(${x},${y}) scale(${scale})`);
  const a = state.analysis && state.analysis.version === state.version ? state.analysis : state.analysis;
  const strokes = (a && a.strokes) || {};
  const derivative = new Set((a && a.derivative) || []);
  const loops = new Set((a && a.loops) || []);
  const faultName = a && a.error ? a.error.element : null;
  const bonds = $("bonds"), nodes = $("nodes");
  bonds.replaceChildren();
  nodes.replaceChildren();
  state.doc.bonds.forEach((b, i) => {
    let t = byName(b.tail);
    const h = byName(b.head);
    if (b.link && !t && h) { // a link from a declared input: drawn from its name
      t = { name: b.tail, kind: "input", x: h.x - 90, y: h.y - 40 };
      const g = svgEl("g", { class: "input-signal" }, bonds);
      svgEl("text", { x: t.x, y: t.y }, g).textContent = b.tail;
    }
    if (!t || !h) return;
    const s = clip(t, h, t), e = clip(h, t, h);
    const len = Math.hypot(e.x - s.x, e.y - s.y) || 1;
    const ux = (e.x - s.x) / len, uy = (e.y - s.y) / len, nx = -uy, ny = ux;
    if (b.link || isSensor(t) || isSensor(h)) { // a signal: no power, no stroke
      const g = svgEl("g", { class: (b.link ? "signal link" : "signal") + (selectedBond(i) ? " selected" : ""),
        [b.link ? "data-link" : "data-signal"]: i }, bonds);
      svgEl("line", { class: "body", x1: s.x, y1: s.y, x2: e.x, y2: e.y, "marker-end": "url(#sig)" }, g);
      svgEl("line", { class: "hit", x1: s.x, y1: s.y, x2: e.x, y2: e.y, "data-bond-hit": i }, g);
      return;
    }
    const g = svgEl("g", { class: "bond" + (selectedBond(i) ? " selected" : ""), "data-bond": i }, bonds);
    svgEl("line", { class: "body", x1: s.x, y1: s.y, x2: e.x, y2: e.y }, g);
    svgEl("line", { class: "hit", x1: s.x, y1: s.y, x2: e.x, y2: e.y, "data-bond-hit": i }, g);
    svgEl("line", { class: "barb", x1: e.x, y1: e.y, x2: e.x - 10 * ux + 6 * nx, y2: e.y - 10 * uy + 6 * ny }, g);
    const end = strokes[String(i)];
    if (end) {
      const p = end === "head" ? e : s;
      svgEl("line", { class: "stroke", "data-stroke": end, x1: p.x + 7 * nx, y1: p.y + 7 * ny, x2: p.x - 7 * nx, y2: p.y - 7 * ny }, g);
    }
    // a two-port's ports without numbers follow the bond's direction: in is .1, out is .2
    const implied = (el, port, number) => (port || !TWO_PORTS.has(el.kind) ? null : number);
    for (const [port, p, sign, el, number] of [[b.tail_port, s, 1, t, 2], [b.head_port, e, -1, h, 1]]) {
      const shown = port || implied(el, port, number);
      if (shown) {
        svgEl("text", { class: port ? "port" : "port implied", x: p.x + sign * 12 * ux + 8 * nx, y: p.y + sign * 12 * uy + 8 * ny }, g).textContent = `.${shown}`;
      }
    }
    const mx = (s.x + e.x) / 2, my = (s.y + e.y) / 2;
    svgEl("text", { x: mx - 12 * nx, y: my - 12 * ny }, g).textContent = i + 1;
    const handle = svgEl("circle", { class: "reverse", cx: mx, cy: my, r: 5, "data-reverse": i }, g);
    svgEl("title", {}, handle).textContent = "reverse the bond";
  });
  for (const e of state.doc.elements) {
    const { w, h } = boxOf(e);
    const classes = ["node"];
    if (isSelected(e.name)) classes.push("selected");
    if (isInstance(e)) classes.push("instance");
    if (derivative.has(e.name)) classes.push("derivative");
    if (loops.has(e.name)) classes.push("algebraic-loop");
    if (faultName === e.name) classes.push("fault");
    if (isBlock(e) || e.kind === "input") classes.push("block");
    if (isField(e)) classes.push("field");
    const g = svgEl("g", { class: classes.join(" "), "data-element": e.name, transform: `translate(${e.x},${e.y})` }, nodes);
    svgEl("rect", { x: -w / 2, y: -h / 2, width: w, height: h, rx: 3 }, g);
    svgEl("text", {}, g).textContent = label(e);
    if (faultName === e.name) svgEl("title", {}, g).textContent = a.error.message;
  }
}

// ---- analysis ----------------------------------------------------------------------
// After an edit the page asks first for the causal strokes (fast: no equations), draws
// them, then for the equations. One request at a time; edits made meanwhile are analysed
// together when it returns.
let busy = false, again = false;
function analyseSoon() {
  if (busy) { again = true; return; }
  busy = true;
  analyse().finally(() => {
    busy = false;
    if (again) { again = false; analyseSoon(); }
  });
}

function showError(out) {
  const box = $("error-box");
  box.hidden = out.ok;
  if (!out.ok) box.textContent = out.error.kind ? `${out.error.kind}: ${out.error.message}` : out.error.message;
}

function failed(version, error) {
  return { version, ok: false, strokes: {}, derivative: [], loops: [],
    error: { message: error.message, element: error.element } };
}

function drawn(version, key) { // the time from the edit to the next frame that shows it
  const editedAt = state.editedAt;
  requestAnimationFrame(() => {
    let row = state.timings.find((r) => r.version === version);
    if (!row) { row = { version }; state.timings.push(row); if (state.timings.length > 100) state.timings.shift(); }
    row[key] = performance.now() - editedAt;
  });
}

async function analyse() {
  const version = state.version;
  let out;
  try {
    out = await call("causality", { document: state.doc });
  } catch (error) { out = failed(version, error); }
  if (version !== state.version) return; // a newer edit is on its way
  state.analysis = { ...out, version };
  state.stroked = version;
  showError(out);
  render();
  drawn(version, "strokes");
  if (out.ok) {
    try {
      out = await call("analyse", { document: state.doc });
    } catch (error) { out = failed(version, error); }
    if (version !== state.version) return;
    state.analysis = { ...out, version };
    showError(out);
    render();
    drawn(version, "equations");
  }
  showEquations(out.ok ? out.mathml : "");
  state.analysed = version;
  modelPanels();
}

function showEquations(mathml) {
  const box = $("equations");
  if (mathml) box.replaceChildren(fromServer(mathml));
  else box.textContent = "";
}

// ---- panels ---------------------------------------------------------------------------
function panels() {
  const sel = state.selection;
  $("element-panel").hidden = !(sel && sel.type === "element");
  $("bond-panel").hidden = !(sel && sel.type === "bond");
  if (sel && sel.type === "element") {
    const e = byName(sel.name);
    if (!e) { $("element-panel").hidden = true; return; }
    $("el-name").value = e.name;
    $("el-kind").value = isField(e) && !NUMBERED.has(e.kind) ? `${e.kind} field` : e.kind;
    $("el-values").value = e.values || "";
    $("el-values").placeholder = HINTS[entryOf(e)] ? `e.g. ${HINTS[entryOf(e)]}` : "";
    $("el-size").value = e.size || "";
    $("el-size-row").hidden = isBlock(e) || isInstance(e) || e.kind === "input";
    $("el-values-row").hidden = e.kind === "input";
    matrixPanel(e);
  } else if (sel && sel.type === "bond") {
    const b = state.doc.bonds[sel.index];
    if (!b) { $("bond-panel").hidden = true; return; }
    $("bond-title").textContent = b.link ? "Signal link" : "Bond";
    $("bond-label").textContent = `${sel.index + 1}: ${b.tail} ${b.link ? "~>" : "→"} ${b.head}`;
    for (const id of ["bond-power"]) $(id).hidden = Boolean(b.link);
    $("bond-causality").value = b.causality || "";
    $("bond-tail-port").value = b.tail_port || "";
    $("bond-head-port").value = b.head_port || "";
  }
}

// a grid for the matrix of a field (n = its ports) or a vector element (n = its size)
function matrixPanel(e) {
  const box = $("el-matrix");
  box.replaceChildren();
  const keys = MATRIX_KEYS[e.kind];
  const ports = state.doc.bonds.flatMap((b) => [b.tail === e.name ? b.tail_port : null,
    b.head === e.name ? b.head_port : null]).filter((p) => Number.isInteger(p));
  const n = e.size > 1 ? e.size : isField(e) ? Math.max(2, ...ports) : 0;
  box.hidden = !(keys && n);
  if (box.hidden) return;
  const found = readMatrix(e.values);
  const key = found && keys.includes(found.key) ? found.key : keys[0];
  const choice = document.createElement("select");
  choice.id = "el-matrix-key";
  for (const k of keys) choice.appendChild(new Option(k, k, false, k === key));
  const grid = document.createElement("div");
  grid.className = "matrix";
  grid.style.gridTemplateColumns = `repeat(${n}, 1fr)`;
  const cells = [];
  for (let i = 0; i < n; i += 1) {
    for (let j = 0; j < n; j += 1) {
      const cell = document.createElement("input");
      cell.dataset.row = i;
      cell.dataset.col = j;
      cell.value = (found && found.rows[i] && found.rows[i][j]) || "";
      cell.placeholder = i === j ? "" : "0";
      grid.appendChild(cell);
      cells.push(cell);
    }
  }
  const write = () => {
    const rows = Array.from({ length: n }, (_, i) => cells.slice(i * n, i * n + n).map((c) => c.value.trim()));
    const name = e.name, chosen = choice.value;
    edit(() => { const el = byName(name); el.values = writeMatrix(el.values || "", chosen, rows); });
    $("el-values").value = byName(name).values;
  };
  for (const cell of cells) cell.addEventListener("change", write);
  choice.addEventListener("change", write);
  const title = document.createElement("div");
  title.textContent = `Matrix (${n} × ${n})`;
  box.append(title, choice, grid);
}

function valueOf(text) {
  const trimmed = text.trim();
  if (trimmed === "") return undefined;
  const number = Number(trimmed);
  return Number.isFinite(number) ? number : trimmed;
}

function table(container, title, names, values, onChange) {
  container.replaceChildren();
  if (!names.length) return;
  const head = document.createElement("div");
  head.textContent = title;
  container.appendChild(head);
  for (const name of names) {
    const row = document.createElement("label");
    row.className = "param-row";
    row.textContent = name;
    const input = document.createElement("input");
    input.dataset.name = name;
    input.value = values[name] ?? "";
    input.addEventListener("change", () => onChange(name, valueOf(input.value)));
    row.appendChild(input);
    container.appendChild(row);
  }
}

function setIn(tableName) {
  return (name, value) => edit((doc) => {
    doc[tableName] = doc[tableName] || {};
    if (value === undefined) delete doc[tableName][name]; else doc[tableName][name] = value;
  });
}

function modelPanels() {
  const a = state.analysis;
  if (document.activeElement && document.activeElement.closest && document.activeElement.closest("#side")) {
    if (document.activeElement.tagName !== "BUTTON") return; // do not rebuild under the cursor
  }
  $("extra").value = state.doc.extra || "";
  $("submodels").value = state.doc.submodels || "";
  $("submodels-row").hidden = !state.doc.submodels;
  if (!a || !a.ok) return;
  if (isText()) { // the file text holds the tables: shown there, not as panels
    for (const id of ["params", "sim-inputs", "sim-initial"]) $(id).replaceChildren();
    const sim = state.doc.simulation || {};
    if (sim.t_end !== undefined) $("t-end").value = sim.t_end;
    return;
  }
  const params = Object.keys(a.params);
  const shown = Object.fromEntries(params.map((p) => [p, state.doc.parameters[p] ?? a.params[p] ?? ""]));
  table($("params"), "Parameters", params, shown, setIn("parameters"));
  table($("sim-inputs"), "Inputs (signals, e.g. step(1, t0=1))", a.inputs, state.doc.inputs || {}, setIn("inputs"));
  table($("sim-initial"), "Initial states", a.states, state.doc.initial || {}, setIn("initial"));
  const sim = state.doc.simulation || {};
  if (sim.t_end !== undefined) $("t-end").value = sim.t_end;
  if (sim.method) $("method").value = sim.method;
}

// ---- simulate and plot ----------------------------------------------------------------
async function simulate() {
  const request = { t_end: Number($("t-end").value) };
  if ($("method").value !== "auto") request.method = $("method").value;
  status("simulating…");
  try {
    const out = await call("simulate", { document: state.doc, request });
    state.result = out;
    $("csv").disabled = false;
    $("energy").textContent = out.energy_residual === null ? "no energy audit for this model"
      : `energy balance relative residual: ${out.energy_residual.toExponential(2)}`;
    choices();
    status("simulated");
  } catch (error) {
    status("simulation failed");
    $("error-box").hidden = false;
    $("error-box").textContent = error.message;
  }
}

function choices() {
  const out = state.result, box = $("series-choice");
  box.replaceChildren();
  const states = (state.analysis && state.analysis.states) || [];
  for (const name of Object.keys(out.series)) {
    const row = document.createElement("label");
    row.style.display = "inline-block";
    row.style.marginRight = "8px";
    const check = document.createElement("input");
    check.type = "checkbox";
    check.style.width = "auto";
    check.checked = states.includes(name);
    check.dataset.series = name;
    check.addEventListener("change", redraw);
    row.append(check, ` ${name}`);
    box.appendChild(row);
  }
  redraw();
}

function redraw() {
  const out = state.result;
  const chosen = [...document.querySelectorAll("#series-choice input:checked")].map((c) => c.dataset.series);
  plot($("plot"), out.t, Object.fromEntries(chosen.map((n) => [n, out.series[n]])));
}

// ---- files ----------------------------------------------------------------------------
function download(name, text, type) {
  const link = document.createElement("a");
  link.href = URL.createObjectURL(new Blob([text], { type }));
  link.download = name;
  link.click();
  setTimeout(() => URL.revokeObjectURL(link.href), 1000);
}

async function open(text, form) {
  try {
    const out = await call("load", { text, form });
    history.push(state.doc);
    state.doc = out.document;
    state.selection = null;
    changed();
    fit();
    status(`opened ${state.doc.name}`);
  } catch (error) {
    status("could not open");
    $("error-box").hidden = false;
    $("error-box").textContent = error.message;
  }
}

async function save() {
  try {
    const out = await call("save", { document: state.doc });
    state.saved = out.text;
    download(`${state.doc.name || "model"}.toml`, out.text, "application/toml");
    status("saved");
  } catch (error) { status(`not saved: ${error.message}`); }
}

async function exportAs(form) {
  try {
    const out = await call("export", { document: state.doc, form });
    state.exported = out.text;
    download(`${state.doc.name || "model"}.${form === "svg" ? "svg" : "txt"}`, out.text,
      form === "svg" ? "image/svg+xml" : "text/plain");
  } catch (error) { status(`not exported: ${error.message}`); }
}

function fit() {
  if (isText()) return;
  const els = state.doc.elements;
  if (!els.length) { state.view = { x: 0, y: 0, scale: 1 }; render(); return; }
  const rect = $("canvas").getBoundingClientRect();
  const xs = els.map((e) => e.x), ys = els.map((e) => e.y);
  const x0 = Math.min(...xs) - 60, x1 = Math.max(...xs) + 60, y0 = Math.min(...ys) - 40, y1 = Math.max(...ys) + 40;
  const scale = Math.min(1.5, rect.width / (x1 - x0), rect.height / (y1 - y0));
  state.view = { scale, x: (rect.width - (x1 - x0) * scale) / 2 - x0 * scale, y: (rect.height - (y1 - y0) * scale) / 2 - y0 * scale };
  render();
}

// ---- pointer --------------------------------------------------------------------------
let drag = null;
function pointerDown(event) {
  const target = event.target;
  const reverseAt = target.closest("[data-reverse]");
  if (reverseAt) { reverse(Number(reverseAt.dataset.reverse)); return; }
  const bondAt = target.closest("[data-bond-hit]");
  if (bondAt) { select({ type: "bond", index: Number(bondAt.dataset.bondHit) }); return; }
  const node = target.closest("[data-element]");
  const at = toModel(event);
  if (node) {
    const name = node.dataset.element;
    if (state.tool === "bond" || event.shiftKey) {
      drag = { kind: "bond", from: name };
    } else if (event.ctrlKey || event.metaKey) {
      toggle(name);
      return;
    } else {
      const e = byName(name);
      drag = { kind: "move", name, dx: e.x - at.x, dy: e.y - at.y, moved: false };
      if (!isSelected(name)) select({ type: "element", name });
      else if (state.selection.type === "elements") { // move the whole selection
        drag.group = state.selection.names.map((n) => ({ n, dx: byName(n).x - at.x, dy: byName(n).y - at.y }));
      }
    }
  } else if (state.armed) {
    place(state.armed, at);
    arm(null);
    return;
  } else {
    select(null);
    drag = { kind: "pan", x: event.clientX - state.view.x, y: event.clientY - state.view.y };
  }
  $("canvas").setPointerCapture(event.pointerId);
}

function pointerMove(event) {
  if (!drag) return;
  const at = toModel(event);
  if (drag.kind === "move") {
    if (!drag.moved) { history.push(state.doc); drag.moved = true; }
    for (const { n, dx, dy } of drag.group || [{ n: drag.name, dx: drag.dx, dy: drag.dy }]) {
      const e = byName(n);
      e.x = Math.round(at.x + dx);
      e.y = Math.round(at.y + dy);
    }
    render();
  } else if (drag.kind === "pan") {
    state.view.x = event.clientX - drag.x;
    state.view.y = event.clientY - drag.y;
    render();
  } else if (drag.kind === "bond") {
    const from = byName(drag.from);
    $("ghost").replaceChildren();
    svgEl("line", { x1: from.x, y1: from.y, x2: at.x, y2: at.y }, $("ghost"));
  }
}

function pointerUp(event) {
  if (!drag) return;
  const done = drag;
  drag = null;
  $("ghost").replaceChildren();
  if (done.kind === "move" && done.moved) { state.version += 1; analyseSoon(); }
  if (done.kind === "bond") {
    const under = document.elementsFromPoint(event.clientX, event.clientY)
      .map((n) => n.closest && n.closest("[data-element]")).find(Boolean);
    if (under) connect(done.from, under.dataset.element);
  }
}

function wheel(event) {
  event.preventDefault();
  const rect = $("canvas").getBoundingClientRect();
  const factor = Math.exp(-event.deltaY * 0.0015);
  const v = state.view;
  const px = event.clientX - rect.left, py = event.clientY - rect.top;
  const scale = Math.min(5, Math.max(0.2, v.scale * factor));
  v.x = px - ((px - v.x) * scale) / v.scale;
  v.y = py - ((py - v.y) * scale) / v.scale;
  v.scale = scale;
  render();
}

function arm(kind) {
  state.armed = kind;
  for (const b of document.querySelectorAll("#palette button")) b.classList.toggle("armed", b.dataset.kind === kind);
  status(kind ? `click the canvas to place ${kind}` : "");
}

function setTool(tool) {
  state.tool = tool;
  $("tool-select").classList.toggle("active", tool === "select");
  $("tool-bond").classList.toggle("active", tool === "bond");
}

function undo() { const s = history.undo(state.doc); if (s) { state.doc = s; select(null); changed(); } }
function redo() { const s = history.redo(state.doc); if (s) { state.doc = s; select(null); changed(); } }

// ---- wiring ---------------------------------------------------------------------------
function palette(kinds) {
  const box = $("palette");
  box.replaceChildren();
  for (const [title, entries] of paletteEntries(kinds)) {
    const head = document.createElement("div");
    head.className = "group";
    head.textContent = title;
    box.appendChild(head);
    for (const entry of entries) {
      const button = document.createElement("button");
      button.textContent = { TransferFunction: "TF(s)", Integrator: "Integ" }[entry] || entry;
      button.dataset.kind = entry;
      button.title = `place a ${entry}` + (HINTS[entry] ? ` (${HINTS[entry]})` : "");
      button.addEventListener("click", () => arm(state.armed === entry ? null : entry));
      box.appendChild(button);
    }
  }
}

function wire() {
  palette(KINDS);
  const canvas = $("canvas");
  canvas.addEventListener("pointerdown", pointerDown);
  canvas.addEventListener("pointermove", pointerMove);
  canvas.addEventListener("pointerup", pointerUp);
  canvas.addEventListener("wheel", wheel, { passive: false });
  $("tool-select").addEventListener("click", () => setTool("select"));
  $("tool-bond").addEventListener("click", () => setTool("bond"));
  $("fit").addEventListener("click", fit);
  $("undo").addEventListener("click", undo);
  $("redo").addEventListener("click", redo);
  $("el-name").addEventListener("change", () => rename(state.selection.name, $("el-name").value.trim()));
  $("el-values").addEventListener("change", () => {
    const name = state.selection.name, values = $("el-values").value;
    edit(() => { byName(name).values = values; });
  });
  $("el-delete").addEventListener("click", removeSelection);
  $("group").addEventListener("click", groupSelection);
  $("submodels").addEventListener("change", () => { const text = $("submodels").value; edit((doc) => { doc.submodels = text; }); });
  $("bond-delete").addEventListener("click", removeSelection);
  $("bond-reverse").addEventListener("click", () => reverse(state.selection.index));
  for (const end of ["tail", "head"]) {
    $(`bond-${end}-port`).addEventListener("change", () => {
      const index = state.selection.index, text = $(`bond-${end}-port`).value.trim();
      const port = text === "" ? null : /^\d+$/.test(text) ? Number(text) : text; // a submodel's port by name
      if (port !== null && !(port >= 1 || /^[A-Za-z_]\w*$/.test(port))) { status("a port is a number from 1 or a submodel's port name"); return; }
      edit((doc) => { doc.bonds[index][`${end}_port`] = port; });
    });
  }
  $("el-size").addEventListener("change", () => {
    const name = state.selection.name, text = $("el-size").value.trim();
    const size = text === "" ? null : Number(text);
    if (size !== null && !(Number.isInteger(size) && size >= 1)) { status("a vector size is a number from 1"); return; }
    edit(() => { const e = byName(name); if (size && size > 1) e.size = size; else delete e.size; });
  });
  $("bond-causality").addEventListener("change", () => {
    const index = state.selection.index, value = $("bond-causality").value || null;
    edit((doc) => { doc.bonds[index].causality = value; });
  });
  $("extra").addEventListener("change", () => { const text = $("extra").value; edit((doc) => { doc.extra = text; }); });
  $("t-end").addEventListener("change", () => { const v = Number($("t-end").value); if (v > 0) edit((doc) => { doc.simulation = { ...doc.simulation, t_end: v }; }); });
  $("simulate").addEventListener("click", simulate);
  $("model-text").addEventListener("change", applyText);
  $("apply-text").addEventListener("click", applyText);
  $("csv").addEventListener("click", () => download(`${state.doc.name || "model"}.csv`, csv(state.result.t, state.result.series), "text/csv"));
  $("save").addEventListener("click", save);
  $("export-bonds").addEventListener("click", () => exportAs("bonds"));
  $("export-svg").addEventListener("click", () => exportAs("svg"));
  $("import-bonds").addEventListener("click", () => {
    const text = window.prompt("Bond-list text (one statement a line; \\n for new lines):", "Se:F -> 1:v");
    if (text) open(text.replaceAll("\\n", "\n"), "bonds");
  });
  $("open-file").addEventListener("change", async (event) => {
    const file = event.target.files[0];
    if (file) open(await file.text(), file.name.endsWith(".toml") ? "toml" : "bonds");
  });
  $("linearize").addEventListener("click", async () => {
    const box = $("linear");
    try {
      const out = await call("linearize", { document: state.doc });
      state.linear = out;
      box.replaceChildren();
      const text = document.createElement("pre");
      text.className = "linear-text";
      text.textContent = linearText(out);
      for (const [what, math] of linearMath(out)) {
        const item = document.createElement("div");
        item.className = "math";
        item.dataset.math = what;
        item.append(math);
        box.appendChild(item);
      }
      const details = document.createElement("details");
      const summary = document.createElement("summary");
      summary.textContent = "as text";
      details.append(summary, text);
      box.appendChild(details);
    } catch (error) { state.linear = { error: error.message }; box.textContent = error.message; }
  });
  document.addEventListener("keydown", (event) => {
    if (event.target.closest && event.target.closest("input, textarea, select")) return;
    if (isText() && !(event.ctrlKey || event.metaKey)) return; // nothing drawn to act on
    if (event.key === "Delete" || event.key === "Backspace") removeSelection();
    else if ((event.ctrlKey || event.metaKey) && event.key === "z") undo();
    else if ((event.ctrlKey || event.metaKey) && event.key === "y") redo();
    else if (event.key === "Escape") { arm(null); setTool("select"); }
    else if (event.key === "b") setTool("bond");
    else if (event.key === "s") setTool("select");
    else if (event.key === "g") groupSelection();
  });
}

async function start() {
  wire();
  render();
  try {
    const out = await call("initial", {});
    for (const kind of out.blocks || []) BLOCKS.add(kind); // signal blocks the server has
    if (out.kinds) palette(out.kinds);
    if (out.document) { state.doc = out.document; status(`opened ${out.source}`); }
  } catch (error) { status(error.message); }
  changed();
  fit();
  document.body.dataset.ready = "true";
}

start();
