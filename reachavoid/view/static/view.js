// reachavoid view: one canvas, plain JavaScript. The server holds the game; this page
// draws it and sends the positions (docs/viewer.md). window.RA exposes the state for the tests.
"use strict";
(function () {
  const TOKEN = window.RA_TOKEN;
  const canvas = document.getElementById("canvas");
  const ctx = canvas.getContext("2d");
  const $ = (id) => document.getElementById(id);
  const S = {
    status: "loading", scene: null, editable: null, legend: [], choices: {}, generation: -1,
    attacker: null, defenders: [], moving: 0, region: null, regions: 0, mode: "setup",
    play: null, aim: null, steps: [], changes: {}, message: "", drag: null, node: null, timer: null, busy: false,
  };
  window.RA = { S: S, toCanvas: toCanvas, fromCanvas: fromCanvas };

  function api(path, body) {
    const opt = { method: body === undefined ? "GET" : "POST", headers: { "X-Reachavoid-Token": TOKEN } };
    if (body !== undefined) { opt.body = JSON.stringify(body); opt.headers["Content-Type"] = "application/json"; }
    return fetch(path, opt).then((r) => {
      const kind = r.headers.get("content-type") || "";
      if (kind.indexOf("json") < 0) return r.ok ? r.text() : Promise.reject(new Error(r.statusText));
      return r.json().then((j) => (r.ok ? j : Promise.reject(Object.assign(new Error(j.error), { status: r.status }))));
    });
  }
  function say(text, ok) { S.message = text || ""; const m = $("message"); m.textContent = text || ""; m.style.color = ok ? "#225" : "#a00"; }
  function setStatus(s, text) { S.status = s; document.body.dataset.status = s; $("status").textContent = text || s; }

  // ---------------------------------------------------------------- geometry
  let view = { x0: 0, y0: 0, s: 1 };
  function fit() {
    const b = S.scene.bounds, pad = 16;
    const s = Math.min((canvas.width - 2 * pad) / (b[2] - b[0]), (canvas.height - 2 * pad) / (b[3] - b[1]));
    view = { x0: b[0] - (canvas.width / s - (b[2] - b[0])) / 2, y1: b[3] + (canvas.height / s - (b[3] - b[1])) / 2, s: s };
  }
  function toCanvas(p) { return [(p[0] - view.x0) * view.s, (view.y1 - p[1]) * view.s]; }
  function fromCanvas(q) { return [q[0] / view.s + view.x0, view.y1 - q[1] / view.s]; }
  function inPoly(p, poly) {
    let inside = false;
    for (let i = 0, j = poly.length - 1; i < poly.length; j = i++) {
      const a = poly[i], b = poly[j];
      if ((a[1] > p[1]) !== (b[1] > p[1]) && p[0] < ((b[0] - a[0]) * (p[1] - a[1])) / (b[1] - a[1]) + a[0]) inside = !inside;
    }
    return inside;
  }
  const isGrid = () => S.scene && S.scene.kind.indexOf("grid") === 0;
  function cellAt(p) { const c = S.scene.cells.find((c) => inPoly(p, c.poly)); return c ? c.name : null; }
  function cellCentre(name) { const k = S.scene.cells.findIndex((c) => c.name === name); return k < 0 ? null : S.scene.centres[k]; }
  function posOf(v) { return isGrid() ? cellCentre(v) : v; }
  function placeAt(p) { return isGrid() ? cellAt(p) : p; }

  // ---------------------------------------------------------------- drawing
  function colour(code) { const l = S.legend.find((x) => x.code === code); return l ? l.colour : "#ffffff"; }
  function legendColour(label) { const l = S.legend.find((x) => x.label === label); return l ? l.colour : "#000"; }
  function path(poly) { ctx.beginPath(); poly.forEach((p, i) => { const q = toCanvas(p); i ? ctx.lineTo(q[0], q[1]) : ctx.moveTo(q[0], q[1]); }); ctx.closePath(); }
  function drawRegion() {
    const r = S.region;
    if (!r) return;
    if (isGrid()) { S.scene.cells.forEach((c, k) => { path(c.poly); ctx.fillStyle = colour(r.codes[k]); ctx.fill(); }); return; }
    const g = r.grid;
    for (let j = 0; j < g.ny; j++) for (let i = 0; i < g.nx; i++) {
      const code = r.codes[j * g.nx + i];
      if (code < 0) continue;
      const q = toCanvas([g.x0 + i * g.h, g.y0 + (j + 1) * g.h]);
      ctx.fillStyle = colour(code); ctx.fillRect(q[0], q[1], g.h * view.s + 0.5, g.h * view.s + 0.5);
    }
  }
  function drawArena() {
    const sc = S.scene;
    if (sc.domain) { path(sc.domain); ctx.strokeStyle = "#606060"; ctx.lineWidth = 1.5; ctx.stroke(); }
    (sc.cells || []).forEach((c) => { path(c.poly); ctx.strokeStyle = "#606060"; ctx.lineWidth = 0.7; ctx.stroke(); });
    sc.obstacles.forEach((o) => { path(o); ctx.fillStyle = legendColour("obstacle"); ctx.fill(); });
    ctx.strokeStyle = legendColour("target edge"); ctx.lineWidth = 3;
    if (sc.target.cell) { const c = sc.cells.find((c) => c.name === sc.target.cell); if (c) { path(c.poly); ctx.stroke(); } }
    else if (sc.target.poly) { path(sc.target.poly); ctx.stroke(); }
    else {
      const q = toCanvas(sc.target.centre);
      ctx.beginPath(); ctx.arc(q[0], q[1], Math.max(sc.target.radius * view.s, 4), 0, 2 * Math.PI);
      ctx.fillStyle = legendColour("target"); ctx.fill(); ctx.stroke();
    }
    if (sc.cells && sc.cells.length <= 100) {
      ctx.fillStyle = "#444"; ctx.font = "10px Helvetica"; ctx.textAlign = "center";
      sc.cells.forEach((c, k) => { const q = toCanvas(S.scene.centres[k]); ctx.fillText(c.name, q[0], q[1] - 12); });
    }
  }
  function robot(p, fill, label, ring) {
    if (!p) return;
    const q = toCanvas(p);
    if (ring) { ctx.beginPath(); ctx.arc(q[0], q[1], ring * view.s, 0, 2 * Math.PI); ctx.setLineDash([4, 3]); ctx.strokeStyle = fill; ctx.lineWidth = 1; ctx.stroke(); ctx.setLineDash([]); }
    ctx.beginPath(); ctx.arc(q[0], q[1], 9, 0, 2 * Math.PI); ctx.fillStyle = fill; ctx.fill();
    ctx.strokeStyle = "#000"; ctx.lineWidth = 1; ctx.stroke();
    ctx.fillStyle = "#fff"; ctx.font = "bold 10px Helvetica"; ctx.textAlign = "center"; ctx.fillText(label, q[0], q[1] + 3.5);
  }
  function drawTrails() {
    const pts = (who) => S.steps.map((s) => posOf(who(s))).filter((p) => p);
    const line = (ps, c) => { if (ps.length < 2) return; path(ps); ctx.strokeStyle = c; ctx.lineWidth = 1.5; ctx.setLineDash([3, 3]); ctx.beginPath(); ps.forEach((p, i) => { const q = toCanvas(p); i ? ctx.lineTo(q[0], q[1]) : ctx.moveTo(q[0], q[1]); }); ctx.stroke(); ctx.setLineDash([]); };
    if (!S.steps.length) return;
    line([posOf(S.steps[0].attacker)].concat(pts((s) => s.attacker_to)), legendColour("attacker"));
    S.defenders.forEach((_, i) => line([posOf(S.steps[0].defenders[i])].concat(pts((s) => s.defenders_to[i])), legendColour("defender")));
  }
  function draw() {
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    if (!S.scene) return;
    drawRegion(); drawArena(); drawTrails();
    const r = S.scene.capture_radius || 0;
    S.defenders.forEach((d, i) => robot(posOf(d), legendColour("defender"), "D" + (S.defenders.length > 1 ? i + 1 : ""), r));
    (S.scene.attackers || []).slice(1).forEach((a) => robot(posOf(a), legendColour("attacker"), "A"));
    robot(posOf(S.attacker), legendColour("attacker"), "A");
    if (S.mode === "play" && S.aim) { const q = toCanvas(S.aim); ctx.beginPath(); ctx.arc(q[0], q[1], 6, 0, 2 * Math.PI); ctx.strokeStyle = legendColour("attacker"); ctx.lineWidth = 2; ctx.stroke(); }
  }

  // ---------------------------------------------------------------- the server's answers
  let regionBusy = false, regionAgain = false;
  function refreshRegion() {
    if (!S.scene || S.scene.kind === "grid-arena") return;
    if (regionBusy) { regionAgain = true; return; }
    regionBusy = true;
    api("api/region", { attacker: S.attacker, defenders: S.defenders, moving: S.moving })
      .then((r) => { S.region = r; S.regions += 1; document.body.dataset.regions = S.regions; draw(); })
      .catch((e) => say(e.message))
      .finally(() => { regionBusy = false; if (regionAgain) { regionAgain = false; refreshRegion(); } });
  }
  function poll() {
    api("api/status").then((st) => {
      if (st.status === "solving") { setStatus("solving", "solving " + st.name + " ..."); setTimeout(poll, 250); return; }
      if (st.status === "failed") { setStatus("failed", "failed"); say(st.error); return; }
      if (st.generation === S.generation) return;
      S.generation = st.generation; S.scene = st.scene; S.editable = st.editable; S.legend = st.legend; S.choices = st.choices;
      S.attacker = st.scene.attacker; S.defenders = st.scene.defenders.slice(); S.changes = {};
      S.region = null; stopPlay(); S.mode = "setup"; S.steps = []; S.play = null;
      fit(); buildLegend(); buildFields(); buildMoving(); loadAutomaton();
      const info = st.scene.kind + (st.scene.realizable === undefined ? "" : (st.scene.realizable ? ", realizable" : ", unrealizable"));
      setStatus("ready", st.name + ": " + info + " (solved in " + st.seconds.toFixed(2) + " s)");
      say(st.scene.not_playable || "", true);
      draw(); refreshRegion();
    }).catch((e) => { setStatus("error", "error"); say(e.message); });
  }
  function buildLegend() {
    $("legend").innerHTML = "";
    S.legend.forEach((l) => {
      if (l.label === "target edge") return;
      const sw = document.createElement("span"); sw.className = "sw"; sw.style.background = l.colour;
      $("legend").appendChild(sw); $("legend").appendChild(document.createTextNode(l.label));
    });
  }
  function buildMoving() {
    const sel = $("moving"); sel.innerHTML = "";
    S.defenders.forEach((_, i) => { const o = document.createElement("option"); o.value = i; o.textContent = "D" + (i + 1); sel.appendChild(o); });
    $("movingbox").style.display = S.defenders.length > 1 ? "" : "none"; S.moving = 0;
  }

  // ---------------------------------------------------------------- play
  function stepOnce() {
    if (!S.scene || !S.scene.playable) { if (S.scene) say(S.scene.not_playable); return Promise.resolve(); }
    if (S.busy) return Promise.resolve();
    if (S.mode !== "play") { S.mode = "play"; S.play = { t: 0, state: null, start: [S.attacker, S.defenders.slice()] }; S.aim = S.aim || posOf(S.attacker); }
    const req = { attacker: S.attacker, defenders: S.defenders, toward: S.aim || posOf(S.attacker), t: S.play.t, state: S.play.state };
    S.busy = true;
    return api("api/step", req).then((r) => {
      if (r.outcome && r.attacker_to === undefined) { stopPlay(); say("game over: " + r.outcome, true); return; }
      S.steps.push(r); document.body.dataset.steps = S.steps.length;
      S.attacker = r.attacker_to; S.defenders = r.defenders_to.slice();
      if (r.t_to !== undefined) { S.play.t = r.t_to; S.play.state = r.state_to; }
      const cmd = r.command ? " (" + r.command.mode + ", verdict " + r.command.verdict + ")" : "";
      $("playinfo").textContent = "step " + S.steps.length + cmd + (r.outcome ? ": " + r.outcome : "");
      if (r.outcome) { stopPlay(); say("game over: " + r.outcome, true); }
      S.node = r.node || null; highlight(); draw(); refreshRegion();
    }).catch((e) => { stopPlay(); say(e.message); }).finally(() => { S.busy = false; });
  }
  function stopPlay() { if (S.timer) { clearInterval(S.timer); S.timer = null; } $("play").textContent = "Play"; }
  function togglePlay() {
    if (S.timer) { stopPlay(); return; }
    $("play").textContent = "Pause"; S.timer = setInterval(stepOnce, 600);
  }
  function reset() {
    stopPlay();
    if (S.play) { S.attacker = S.play.start[0]; S.defenders = S.play.start[1].slice(); }
    S.mode = "setup"; S.play = null; S.steps = []; S.aim = null; S.node = null; highlight();
    $("playinfo").textContent = ""; say(""); draw(); refreshRegion();
  }

  // ---------------------------------------------------------------- mouse and keys
  function eventPoint(ev) { const b = canvas.getBoundingClientRect(); return fromCanvas([ev.clientX - b.left, ev.clientY - b.top]); }
  function near(p, v) { const a = posOf(v); if (!a) return false; const q = toCanvas(a), r = toCanvas(p); return Math.hypot(q[0] - r[0], q[1] - r[1]) <= 12; }
  canvas.addEventListener("mousedown", (ev) => {
    if (!S.scene) return;
    const p = eventPoint(ev), tool = $("tool").value;
    if (tool !== "robots") { editAt(p, tool); return; }
    if (S.mode === "play") { S.aim = p; S.drag = "aim"; draw(); return; }
    if (near(p, S.attacker)) { S.drag = "attacker"; return; }
    const k = S.defenders.findIndex((d) => near(p, d));
    S.drag = "defender"; S.moving = k >= 0 ? k : S.moving; $("moving").value = S.moving;
    moveTo(p);
  });
  canvas.addEventListener("mousemove", (ev) => { if (S.drag) moveTo(eventPoint(ev)); });
  window.addEventListener("mouseup", () => { if (S.drag === "obstacle") S.drag = null; S.drag = null; });
  function moveTo(p) {
    if (S.drag === "aim") { S.aim = p; draw(); return; }
    if (S.drag === "obstacle") { dragObstacle(p); return; }
    const v = placeAt(p);
    if (v === null) return;
    if (S.drag === "attacker") S.attacker = v; else S.defenders[S.moving] = v;
    draw(); refreshRegion();
  }
  canvas.addEventListener("keydown", (ev) => {
    const dirs = { ArrowRight: [1, 0], ArrowLeft: [-1, 0], ArrowUp: [0, 1], ArrowDown: [0, -1] };
    const d = dirs[ev.key];
    if (!d || !S.scene) return;
    ev.preventDefault();
    const a = posOf(S.attacker), h = S.scene.step || 1;
    S.aim = [a[0] + d[0] * h, a[1] + d[1] * h];
    stepOnce();
  });

  // ---------------------------------------------------------------- editing
  function editAt(p, tool) {
    const sc = S.scene;
    if (tool === "target") {
      const v = isGrid() ? cellAt(p) : p;
      if (v === null) return;
      S.changes.target = v;
      if (isGrid()) sc.target = { cell: v }; else sc.target = Object.assign({}, sc.target, { centre: p, poly: undefined });
      say("target moved: re-solve to see its regions", true); draw(); return;
    }
    if (isGrid()) {
      const obs = (S.changes.obstacles || S.editable.obstacles).slice(), c = cellAt(p), k = sc.obstacle_names.findIndex((n, i) => inPoly(p, sc.obstacles[i]));
      if (k >= 0) { obs.splice(obs.indexOf(sc.obstacle_names[k]), 1); }
      else if (c) { obs.push(c); }
      S.changes.obstacles = obs; say("obstacles: " + (obs.join(", ") || "none") + " (re-solve to apply)", true); return;
    }
    const k = sc.obstacles.findIndex((o) => inPoly(p, o));
    if (k >= 0) { S.drag = "obstacle"; S.dragFrom = p; S.dragIndex = k; }
  }
  function dragObstacle(p) {
    const o = S.scene.obstacles[S.dragIndex], dx = p[0] - S.dragFrom[0], dy = p[1] - S.dragFrom[1];
    S.scene.obstacles[S.dragIndex] = o.map((q) => [q[0] + dx, q[1] + dy]); S.dragFrom = p;
    S.changes.obstacles = S.scene.obstacles; S.region = null; draw();
  }
  function buildFields() {
    const box = $("fields"); box.innerHTML = "";
    Object.keys(S.editable).forEach((k) => {
      const v = S.editable[k], ch = S.choices[k];
      if (!ch && typeof v !== "number") return;
      const lab = document.createElement("label"); lab.textContent = k + " ";
      let inp;
      if (ch) { inp = document.createElement("select"); ch.forEach((c) => { const o = document.createElement("option"); o.value = JSON.stringify(c); o.textContent = String(c); if (c === v) o.selected = true; inp.appendChild(o); }); }
      else { inp = document.createElement("input"); inp.type = "number"; inp.step = "any"; inp.value = v; }
      inp.dataset.field = k; inp.id = "field-" + k; lab.appendChild(inp); box.appendChild(lab);
    });
  }
  function fieldChanges() {
    const out = Object.assign({}, S.changes);
    document.querySelectorAll("#fields [data-field]").forEach((inp) => {
      const k = inp.dataset.field, v = inp.tagName === "SELECT" ? JSON.parse(inp.value) : Number(inp.value);
      if (v !== S.editable[k]) out[k] = v;
    });
    const one = (v) => (isGrid() ? v : v);
    if (S.scene.kind !== "grid-arena") {
      if (S.editable.attackers === undefined) out.attacker = one(S.attacker);
      if (S.editable.defenders !== undefined && S.editable.defenders !== null) out.defenders = S.defenders.slice();
      else out.defender = one(S.defenders[0]);
    }
    return out;
  }
  function resolve() {
    stopPlay();
    api("api/edit", { changes: fieldChanges() }).then(() => { setStatus("solving", "solving ..."); S.generation = -2; setTimeout(poll, 200); })
      .catch((e) => say(e.message));
  }
  function save() {
    api("api/save", { name: $("savename").value }).then((r) => say("saved " + r.saved, true)).catch((e) => say(e.message));
  }

  // ---------------------------------------------------------------- the automaton
  function loadAutomaton() {
    $("automaton").innerHTML = "";
    if (!S.scene.automaton) return;
    api("api/automaton.svg").then((text) => {
      const doc = new DOMParser().parseFromString(text, "image/svg+xml");
      doc.querySelectorAll("script").forEach((s) => s.remove());
      $("automaton").appendChild(document.importNode(doc.documentElement, true)); highlight();
    }).catch((e) => say(e.message));
  }
  function highlight() {
    document.querySelectorAll("#automaton g.node").forEach((g) => {
      const t = g.querySelector("title"), shape = g.querySelector("ellipse, polygon");
      if (!t || !shape) return;
      if (!shape.dataset.fill) shape.dataset.fill = shape.getAttribute("fill") || "";
      const on = t.textContent === S.node;
      shape.setAttribute("fill", on ? "#ff9900" : shape.dataset.fill); g.classList.toggle("current", on);
    });
  }

  $("step").addEventListener("click", () => stepOnce());
  $("play").addEventListener("click", togglePlay);
  $("reset").addEventListener("click", reset);
  $("resolve").addEventListener("click", resolve);
  $("save").addEventListener("click", save);
  $("moving").addEventListener("change", (ev) => { S.moving = Number(ev.target.value); refreshRegion(); });
  window.RA.step = stepOnce;
  window.RA.regionBusy = () => regionBusy || regionAgain;
  poll();
})();
