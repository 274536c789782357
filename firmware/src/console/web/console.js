// The snake3 operator console: telemetry and the state over one Server-Sent Events stream a
// browser (/api/telemetry, shared by the tabs through stream-worker.js), drawn into uPlot plots
// and a side view of the body, and the controls (POST /api/start, /api/stop, /api/relax,
// /api/gait with the bearer token). Nothing here is polled: when no event has come for 1 s the
// page says DISCONNECTED and disables the controls until a run answers again.
"use strict";
(function () {
  const STALE_MS = 1000;  // no event this long: disconnected
  const KEEP_S = 60;      // history kept (the longest window)
  const COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
                  "#7f7f7f", "#bcbd22", "#17becf"];
  const $ = (id) => document.getElementById(id);
  // For scripts (the browser test) and the curious: what the page has seen and drawn.
  const stats = (window.snake3 = { samples: 0, draws: 0, state: null, lastAnswer: null, runId: null,
                                   posts: 0, connected: false, resets: 0, streamKind: null });

  // --- token: #token=... in the address (kept in this browser, then removed), or asked for ---
  const fromHash = new URLSearchParams(location.hash.slice(1)).get("token");
  if (fromHash) {
    localStorage.setItem("snake3-token", fromHash);
    history.replaceState(null, "", location.pathname + location.search);
  }
  let token = localStorage.getItem("snake3-token") || "";
  function showTokenState(text) { $("tokenstate").textContent = text || (token ? "token set" : "no token yet"); }
  showTokenState();
  function askToken(why) {
    return new Promise((resolve) => {
      const d = $("tokendlg");
      $("tokenwhy").textContent = why;
      $("token").value = "";
      d.onclose = () => {
        const v = $("token").value.trim();
        if (d.returnValue === "ok" && v) {
          token = v;
          localStorage.setItem("snake3-token", v);
          showTokenState();
          resolve(true);
        } else {
          resolve(false);
        }
      };
      d.showModal();
    });
  }
  $("tokenbtn").addEventListener("click", () => askToken("The run's token (from the token file)."));

  // A control request; asks for the token first if there is none, and again once if refused.
  async function post(path, body) {
    if (!token && !(await askToken("This control needs the run's token (none is set in this browser)."))) {
      return { status: 0, body: { error: "not sent: no token (press Token… to give it)" } };
    }
    for (let attempt = 0; ; attempt++) {
      let r;
      try {
        stats.posts++;
        r = await fetch(path, {
          method: "POST",
          headers: { "Authorization": "Bearer " + token, "Content-Type": "application/json" },
          body: JSON.stringify(body || {}),
        });
      } catch (e) {
        return { status: 0, body: { error: "no answer from snake3 (" + e.message + ")" } };
      }
      let j = {};
      try { j = await r.json(); } catch (e) { j = { error: "HTTP " + r.status }; }
      if (r.status === 401 && attempt === 0) {
        showTokenState("token rejected");
        if (await askToken("Token rejected: this run has a new token (a new run makes one). Give the one in its token file.")) continue;
      }
      return { status: r.status, body: j };
    }
  }

  // --- messages: the latest answer, with its time; a newer one always replaces it ---
  function answer(text, cls) {
    const a = $("answer");
    a.textContent = new Date().toLocaleTimeString() + " — " + text;
    a.className = "answer " + (cls || "");
    stats.lastAnswer = text;
  }

  // --- plots ---
  let joints = 0, posPlot = null, loadPlot = null, xs = [], cols = null, tmax = null, jrange = 1.1;
  let paused = false, windowS = 10, shown = [];
  const width = () => Math.max(260, $("pos").parentElement.clientWidth - 4);
  const plotHeight = () => (window.innerWidth < 700 ? 150 : 170);

  function resetPlots() {
    if (posPlot) { posPlot.destroy(); loadPlot.destroy(); }
    posPlot = loadPlot = null;
    joints = 0; xs = []; cols = null;
    comTrace = []; com0 = null; latest = null;
    $("jointchips").textContent = "";
    stats.resets++;
  }
  function makePlots(n) {
    joints = n;
    xs = [];
    cols = { goal: [], pos: [], load: [] };
    for (let j = 0; j < n; j++) { cols.goal.push([]); cols.pos.push([]); cols.load.push([]); }
    if (shown.length !== n) shown = new Array(n).fill(true);
    // Fixed scales: the joints' range and the run's torque limit (so the plots never rescale
    // to a flat line around 0).
    const base = (unit, range) => ({
      width: width(), height: plotHeight(), legend: { show: false },
      scales: { x: { time: false }, y: { range: () => range() } },
      axes: [{ label: "run time t (s)", size: 36 },
             { label: unit, size: 52, values: (u, v) => v.map((x) => x.toFixed(1)),
               // Ticks at the limit, half of it and 0, whatever the plot's height.
               splits: () => { const r = range()[1] / 1.1; return [-r, -r / 2, 0, r / 2, r]; } }],
      cursor: { show: false },
    });
    const ps = [{}];
    for (let j = 0; j < n; j++) {
      ps.push({ label: "goal " + (j + 1), stroke: COLORS[j % 10], dash: [5, 4], width: 1, show: shown[j] });
      ps.push({ label: "pos " + (j + 1), stroke: COLORS[j % 10], width: 1.5, show: shown[j] });
    }
    posPlot = new uPlot(Object.assign(base("rad", () => [-jrange * 1.1, jrange * 1.1]), { series: ps }), posData(), $("pos"));
    const ls = [{}];
    for (let j = 0; j < n; j++) ls.push({ label: "load " + (j + 1), stroke: COLORS[j % 10], width: 1.5, show: shown[j] });
    ls.push({ label: "+limit", stroke: "#c0262d", dash: [8, 4], width: 2 });
    ls.push({ label: "−limit", stroke: "#c0262d", dash: [8, 4], width: 2 });
    loadPlot = new uPlot(Object.assign(base("N·m", () => [-(tmax || 1.5) * 1.1, (tmax || 1.5) * 1.1]), { series: ls }), loadData(), $("load"));
    const chips = $("jointchips");
    chips.textContent = "";
    for (let j = 0; j < n; j++) {
      const l = document.createElement("label");
      l.className = "chip";
      l.style.borderColor = COLORS[j % 10];
      const cb = document.createElement("input");
      cb.type = "checkbox"; cb.checked = shown[j]; cb.id = "show" + (j + 1);
      cb.addEventListener("change", () => {
        shown[j] = cb.checked;
        posPlot.setSeries(1 + 2 * j, { show: cb.checked });
        posPlot.setSeries(2 + 2 * j, { show: cb.checked });
        loadPlot.setSeries(1 + j, { show: cb.checked });
      });
      const v = document.createElement("span");
      v.id = "live" + (j + 1);
      l.append(cb, " J" + (j + 1) + " ", v);
      chips.append(l);
    }
  }
  window.addEventListener("resize", () => {
    if (!posPlot) return;
    posPlot.setSize({ width: width(), height: plotHeight() });
    loadPlot.setSize({ width: width(), height: plotHeight() });
  });
  // What the window shows: the samples of the last windowS seconds.
  function visibleFrom() {
    if (!xs.length) return 0;
    const t1 = xs[xs.length - 1] - windowS;
    let i = 0;
    while (i < xs.length && xs[i] < t1) i++;
    return i;
  }
  function posData() {
    const i0 = visibleFrom();
    const d = [xs.slice(i0)];
    for (let j = 0; j < joints; j++) { d.push(cols.goal[j].slice(i0)); d.push(cols.pos[j].slice(i0)); }
    return d;
  }
  function loadData() {
    const i0 = visibleFrom();
    const x = xs.slice(i0);
    const d = [x];
    for (let j = 0; j < joints; j++) d.push(cols.load[j].slice(i0));
    const lim = tmax || 1.5;
    d.push(x.map(() => lim));
    d.push(x.map(() => -lim));
    return d;
  }

  let latest = null, dirty = false, comTrace = [], com0 = null, extraStart = null;
  function onSample(s) {
    if (!posPlot) {
      let n = 0;
      while (("goal" + (n + 1)) in s) n++;
      makePlots(n);
    }
    stats.samples++;
    latest = s;
    xs.push(s.t);
    for (let j = 0; j < joints; j++) {
      cols.goal[j].push(s["goal" + (j + 1)]);
      cols.pos[j].push(s["pos" + (j + 1)]);
      cols.load[j].push(s["load" + (j + 1)]);
    }
    while (xs.length > 1 && xs[xs.length - 1] - xs[0] > KEEP_S) {
      xs.shift();
      for (const k of ["goal", "pos", "load"]) for (const c of cols[k]) c.shift();
    }
    if (typeof s.com_x_m === "number") {
      if (com0 === null) com0 = extraStart && typeof extraStart.com_x_m === "number" ? extraStart.com_x_m : s.com_x_m;
      comTrace.push([s.com_x_m, s.com_z_m]);
      if (comTrace.length > 1500) comTrace.shift();
    }
    if (!dirty) {
      // At most 10 redraws a second (the stream brings 25 samples): ten tabs of one laptop, or
      // a phone, stay light.
      dirty = true;
      setTimeout(() => requestAnimationFrame(draw), Math.max(0, lastDraw + 100 - performance.now()));
    }
  }
  let lastDraw = 0;
  function draw() {
    dirty = false;
    lastDraw = performance.now();
    if (!posPlot) return;
    for (let j = 0; j < joints; j++) {
      const v = latest && latest["pos" + (j + 1)];
      const e = $("live" + (j + 1));
      if (e) e.textContent = typeof v === "number" ? v.toFixed(2) : "–";
    }
    if (!paused) {
      posPlot.setData(posData());
      loadPlot.setData(loadData());
    }
    drawBody();
    stats.draws++;
  }

  // --- side view: the links from the present joint angles (forward kinematics of the chain),
  // rested on the floor by its lower edge under the CoM (as the planner rests the body on a flat
  // floor), over the configuration's terrain in metres from the head tip's start: a gap is a
  // break in the floor line, a step a change of its level. Where the body is: on the physics
  // backend its CoM at com_x_m (forward from the start) and com_z_m (less its height at the
  // start); elsewhere it is drawn at its start, the head tip at 0 (nothing measures its travel).
  // The view follows the head; the floor's 50 mm marks stay on the ground. ---
  let links = [], terrain = [];
  // The floor's level at d (m ahead of the head's start), null over a gap.
  function floorAt(d) {
    let z = 0;
    for (const f of terrain) {
      if (f.gap && d > f.gap.at && d < f.gap.at + f.gap.width) return null;
      if (f.step && d >= f.step.at) z += f.step.height;
    }
    return z;
  }
  // The level just before d (the side a body arriving head first comes from).
  function levelBefore(d) {
    let z = 0;
    for (const f of terrain) if (f.step && d > f.step.at) z += f.step.height;
    return z;
  }
  // The lower convex hull of points sorted by x (Andrew's monotone chain).
  function lowerHull(ps) {
    const p = ps.slice().sort((a, b) => a[0] - b[0]), h = [];
    const cross = (o, a, b) => (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    for (const q of p) {
      while (h.length >= 2 && cross(h[h.length - 2], h[h.length - 1], q) <= 0) h.pop();
      h.push(q);
    }
    return h;
  }
  function drawBody() {
    const cv = $("side"), g = cv.getContext("2d");
    g.clearRect(0, 0, cv.width, cv.height);
    if (!latest || links.length !== joints + 1) return;
    // The chain in the body's frame: the head tip at 0, the links going back along +x, y up.
    const pts = [[0, 0]];
    let th = 0;
    for (let k = 0; k < links.length; k++) {
      if (k > 0) {
        const p = latest["pos" + k];
        th += (typeof p === "number") ? p : latest["goal" + k];
      }
      const [x, y] = pts[pts.length - 1];
      pts.push([x + links[k] * Math.cos(th), y + links[k] * Math.sin(th)]);
    }
    const total = links.reduce((a, b) => a + b, 0);
    const comOf = (b) => {
      let cx = 0, cy = 0;
      for (let k = 0; k < links.length; k++) {
        cx += links[k] * (b[k][0] + b[k + 1][0]) / 2;
        cy += links[k] * (b[k][1] + b[k + 1][1]) / 2;
      }
      return [cx / total, cy / total];
    };
    // Rest it: the edge of its lower hull under the CoM level (forward is -x in this frame).
    let c = comOf(pts), hull = lowerHull(pts), rot = 0;
    for (let i = 0; i + 1 < hull.length; i++) {
      if (hull[i][0] <= c[0] && c[0] <= hull[i + 1][0] && hull[i + 1][0] > hull[i][0]) {
        rot = -Math.atan2(hull[i + 1][1] - hull[i][1], hull[i + 1][0] - hull[i][0]);
      }
    }
    const body = pts.map(([x, y]) => [x * Math.cos(rot) - y * Math.sin(rot), x * Math.sin(rot) + y * Math.cos(rot)]);
    c = comOf(body);
    const minY = Math.min(...body.map((p) => p[1]));
    // In the terrain's frame: d forward (m from the head tip's start), z up.
    const measured = typeof latest.com_x_m === "number";
    // Along the ground: the CoM at com_x_m when measured, else the head tip at the start. Up:
    // the lowest point on the floor under the CoM (over a gap: the level before it).
    const dHead = measured ? latest.com_x_m + c[0] : 0;
    const under = floorAt(dHead - c[0]);
    const zOff = (under === null ? levelBefore(dHead - c[0]) : under) - minY;
    const world = body.map(([x, y]) => [dHead - x, y + zOff]);
    const ahead = terrain.length ? 0.32 : 0.07;
    const scale = terrain.length ? (cv.width - 40) / (total + ahead) : (cv.width - 160) / total;  // px per m
    const headPx = cv.width - 20 - ahead * scale;
    let zmin = 0, zmax = 0, zsum = 0;
    for (const f of terrain) if (f.step) { zsum += f.step.height; zmin = Math.min(zmin, zsum); zmax = Math.max(zmax, zsum); }
    const floor0 = cv.height - 30 + Math.max(zmin * scale, -60);  // the start's level (px)
    const X = (d) => headPx - (dHead - d) * scale, Y = (z) => floor0 - z * scale;
    const d0 = dHead - (headPx - 10) / scale, d1 = dHead + (cv.width - 10 - headPx) / scale;
    // The floor: its pieces between the terrain's edges; a gap is the break between two.
    const side = { placed: measured ? "com_x_m" : "start", headD: dHead, gaps: [], steps: [], pieces: 0, floorPx: [] };
    const edges = [d0, d1];
    for (const f of terrain) {
      if (f.gap) edges.push(f.gap.at, f.gap.at + f.gap.width);
      if (f.step) edges.push(f.step.at);
    }
    const cuts = [...new Set(edges.filter((e) => e >= d0 && e <= d1))].sort((a, b) => a - b);
    g.strokeStyle = "#6b7280"; g.lineWidth = 2; g.fillStyle = "#5b6475"; g.font = "11px system-ui";
    g.beginPath();
    let prev = null;  // the end of the last piece drawn: [d, z]
    for (let i = 0; i + 1 < cuts.length; i++) {
      const a = cuts[i], b = cuts[i + 1];
      if (b - a < 1e-9) continue;
      const z = floorAt((a + b) / 2);
      if (z === null) { prev = null; continue; }
      if (prev && Math.abs(prev[0] - a) < 1e-9) g.lineTo(X(a), Y(z));  // a step's riser
      else g.moveTo(X(a), Y(z));
      g.lineTo(X(b), Y(z));
      prev = [b, z];
      side.pieces++;
      side.floorPx.push([X(a), X(b), Y(z)]);
    }
    g.stroke();
    for (const f of terrain) {
      if (f.gap) {
        const a = f.gap.at, b = a + f.gap.width;
        if (b < d0 || a > d1) continue;
        // The trench's walls, dashed down to the canvas' edge: deeper than the robot is tall.
        g.save(); g.setLineDash([4, 3]); g.strokeStyle = "#9aa1ad"; g.beginPath();
        for (const e of [a, b]) { const z = floorAt(e === a ? a - 1e-6 : b + 1e-6); if (z !== null) { g.moveTo(X(e), Y(z)); g.lineTo(X(e), cv.height); } }
        g.stroke(); g.restore();
        g.fillStyle = "#c0262d";
        g.fillText("gap " + f.gap.width.toFixed(2) + " m at " + a.toFixed(2) + " m", Math.max(12, X(a) + 2), cv.height - 4);
        side.gaps.push([X(a), X(b)]);
      } else if (f.step) {
        if (f.step.at < d0 || f.step.at > d1) continue;
        g.fillStyle = "#2f6fb5";
        g.fillText("step " + (f.step.height > 0 ? "+" : "−") + Math.abs(f.step.height * 1000).toFixed(0) + " mm at " +
                   f.step.at.toFixed(2) + " m", Math.min(cv.width - 150, X(f.step.at) + 4), Y(Math.max(floorAt(f.step.at - 1e-6) || 0, floorAt(f.step.at) || 0)) - 6);
        side.steps.push(X(f.step.at));
      }
    }
    // The floor's marks every 50 mm, fixed to the ground (they slide back as the body moves on),
    // and the start (d = 0).
    g.strokeStyle = "#9aa1ad"; g.lineWidth = 1; g.fillStyle = "#5b6475";
    for (let m = Math.ceil(d0 / 0.05); m * 0.05 <= d1; m++) {
      const d = m * 0.05, z = floorAt(d);
      if (z === null) continue;
      g.beginPath(); g.moveTo(X(d), Y(z)); g.lineTo(X(d), Y(z) + (m % 2 ? 4 : 7)); g.stroke();
    }
    if (0 >= d0 && 0 <= d1) { g.fillText("start", X(0) - 12, Y(floorAt(0) || 0) + 18); }
    g.fillText("marks every 50 mm of floor" + (terrain.length ? "; the terrain in m from the head's start" : ""), 12, 14);
    g.strokeStyle = "#1d2330"; g.lineWidth = 6; g.lineCap = "round"; g.lineJoin = "round";
    g.beginPath();
    world.forEach(([d, z], i) => (i ? g.lineTo(X(d), Y(z)) : g.moveTo(X(d), Y(z))));
    g.stroke();
    g.fillStyle = "#c98a12";
    for (let i = 1; i < world.length - 1; i++) { g.beginPath(); g.arc(X(world[i][0]), Y(world[i][1]), 4, 0, 7); g.fill(); }
    g.fillStyle = "#1f8a4c";
    g.beginPath(); g.arc(X(world[0][0]), Y(world[0][1]), 7, 0, 7); g.fill();
    g.fillStyle = "#1d2330"; g.font = "12px system-ui"; g.fillText("head", X(world[0][0]) - 12, Y(world[0][1]) - 12);
    const travelled = comTrace.length && com0 !== null ? comTrace[comTrace.length - 1][0] - com0 : 0;
    if (comTrace.length > 1) {
      // The CoM's path (physics backend), on the ground's frame: it ends at the body's CoM.
      // Its height as the change since the start, on the start's floor line (where the body's
      // axis line lay).
      const z0 = extraStart && typeof extraStart.com_z_m === "number" ? extraStart.com_z_m : comTrace[0][1];
      const cz = (z) => z - z0;
      g.strokeStyle = "#d62728"; g.lineWidth = 1.5; g.beginPath();
      comTrace.forEach(([x, z], i) => (i ? g.lineTo(X(x), Y(cz(z))) : g.moveTo(X(x), Y(cz(z)))));
      g.stroke();
      const [lx, lz] = comTrace[comTrace.length - 1];
      g.fillStyle = "#d62728"; g.fillText("CoM path", X(lx) + 6, Y(cz(lz)) - 8);
      $("travel").textContent = "— CoM travelled " + (travelled * 1000).toFixed(1) + " mm since the run's start" +
        (terrain.length ? "; the body placed by the measured CoM" : "");
    } else {
      $("travel").textContent = "— travel not measured on this backend (sim.backend: physics reports the CoM)" +
        (terrain.length ? "; the body drawn at its start" : "");
    }
    stats.side = side;
  }

  // --- the stream: one a browser (a SharedWorker) or one for this tab ---
  let lastEvent = 0, runId = null, over = false, lastState = null;
  function onEvent(m) {
    // Only data counts: the stream's own open and error events say nothing of the run.
    if (m.type !== "sample" && m.type !== "state" && m.type !== "end") return;
    lastEvent = performance.now();
    if (m.type === "sample") {
      if (!over) onSample(JSON.parse(m.data));
    } else {
      showState(JSON.parse(m.data), m.type === "end");
    }
    if (!stats.connected) setConnected(true);
  }
  if (window.SharedWorker) {
    try {
      const w = new SharedWorker("/assets/stream-worker.js", { name: "snake3-stream" });
      w.port.onmessage = (e) => onEvent(e.data);
      w.port.start();
      window.addEventListener("pagehide", () => w.port.postMessage("bye"));
      stats.streamKind = "shared";
    } catch (e) {
      startStream(onEvent);
      stats.streamKind = "tab";
    }
  } else {
    startStream(onEvent);
    stats.streamKind = "tab";
  }

  // --- connection: DISCONNECTED after 1 s without an event ---
  function setConnected(ok) {
    if (stats.connected && !ok) stats.disconnectedAt = Date.now();  // when it was said
    stats.connected = ok;
    document.body.classList.toggle("disconnected", !ok);
    if (!ok) {
      const b = $("state");
      const ago = lastEvent ? ((performance.now() - lastEvent) / 1000).toFixed(0) : "–";
      if (over && lastState) {
        // The run ended and said so: its final state stays, with the silence since.
        b.textContent = lastState.state + " — run over, snake3 not answering (last data " + ago + " s ago)";
      } else {
        b.textContent = lastEvent ? "DISCONNECTED — last data " + ago + " s ago" : "connecting…";
        b.dataset.state = lastEvent ? "disconnected" : "connecting";
        stats.state = b.dataset.state;
      }
    }
    updateControls();
  }
  setInterval(() => {
    if (!lastEvent || performance.now() - lastEvent > STALE_MS) setConnected(false);
  }, 250);

  // --- state ---
  const fmt = (v, d) => (typeof v === "number" ? v.toFixed(d) : "–");
  let formSet = false;
  const FIELDS = {
    alpha: { step: 0.01, digits: 2, name: "α", unit: "rad" },
    kn: { step: 0.05, digits: 2, name: "Kn", unit: "" },
    wave_speed: { step: 0.001, digits: 3, name: "wave speed", unit: "m/s" },
  };
  const roundTo = (v, f) => Number((Math.round(v / f.step) * f.step).toFixed(f.digits));
  function setRanges(r) {
    if (!r) return;
    const max = { alpha: r.alpha_max, kn: r.kn_max, wave_speed: r.wave_speed_max };
    for (const id of Object.keys(FIELDS)) {
      const f = FIELDS[id];
      if (typeof max[id] !== "number") continue;
      f.max = Math.floor(max[id] / f.step) * f.step;
      f.min = f.step;
      for (const e of [$(id), $(id + "_n")]) { e.min = f.min.toFixed(f.digits); e.max = f.max.toFixed(f.digits); }
    }
    $("ranges").textContent = "ranges from the limits: α ≤ " + FIELDS.alpha.max.toFixed(2) + " rad, Kn ≤ " +
      FIELDS.kn.max.toFixed(2) + ", wave speed ≤ " + FIELDS.wave_speed.max.toFixed(3) + " m/s";
  }
  function setField(id, v) {
    const f = FIELDS[id];
    let r = roundTo(v, f);
    $(id + "_n").value = r.toFixed(f.digits);
    $(id).value = r;
  }
  const ENDED = ["holding", "relaxed", "fault", "done"];
  function showState(s, isEnd) {
    if (s.run_id && s.run_id !== runId) {
      // A new run (a restart on the same port): fresh plots, the form from its gait.
      if (runId !== null) { resetPlots(); answer("a new run (" + s.run_id + ") is connected: plots restarted"); }
      runId = s.run_id;
      stats.runId = runId;
      stats.seen = {};
      over = false;
      formSet = false;
      $("runid").textContent = "run " + runId;
    }
    lastState = s;
    extraStart = s.start || null;
    over = !!s.final || isEnd;
    let label = s.state;
    if (s.waiting_for_start) label += " (waiting for start)";
    else if (s.state === "gait" && s.blending) label += " (blending)";
    if (over) label += " — run over";
    const b = $("state");
    b.textContent = label;
    b.dataset.state = s.state;
    stats.state = s.state;
    stats.seen = stats.seen || {};
    if (!stats.seen[s.state]) stats.seen[s.state] = Date.now();  // when each state was first shown
    $("robot").textContent = s.robot || "";
    $("t").textContent = fmt(s.t, 2);
    $("rate").textContent = fmt(s.rate_hz, 1);
    $("late").textContent = fmt(s.worst_late_us, 0);
    const bus = s.bus || {};
    $("buserr").textContent = String((bus.timeouts || 0) + (bus.checksum_errors || 0) + (bus.wrong_ids || 0) +
      (bus.truncated || 0) + (bus.collisions || 0) + (bus.port_errors || 0));
    const f = $("fault");
    if (s.fault) {
      f.hidden = false;
      f.textContent = "Fault: " + (s.fault.text || (s.fault.kind + (s.fault.joint ? " at joint " + s.fault.joint : "")));
    } else {
      f.hidden = true;
    }
    const hint = $("hint");
    if (s.state === "fault" || (over && s.state === "holding")) {
      hint.hidden = false;
      hint.textContent = over
        ? "The run is over; the servos that answer still hold torque. To take it off: `snake3 relax` on the board."
        : "The servos that answer still hold torque: press RELAX while snake3 runs, or `snake3 relax` on the board after.";
    } else {
      hint.hidden = true;
    }
    $("start").hidden = !s.can_start;
    if (Array.isArray(s.link_length_m)) {
      links = s.link_length_m;
      $("lift_links").max = String(Math.max(1, links.length - 1));
    }
    if (Array.isArray(s.terrain)) terrain = s.terrain;
    showLift(s.head_lift);
    const lim = typeof s.usable_torque_nm === "number" ? s.usable_torque_nm : s.max_torque_nm;
    if (typeof lim === "number" && lim !== tmax) {
      tmax = lim;
      $("tmax").textContent = lim.toFixed(2);
    }
    setRanges(s.ranges);
    if (s.ranges && typeof s.ranges.alpha_max === "number") jrange = s.ranges.alpha_max;
    $("inuse").textContent = typeof s.alpha === "number"
      ? "α " + s.alpha.toFixed(2) + " rad, Kn " + s.kn.toFixed(2) + ", " + s.wave_speed.toFixed(3) + " m/s " +
        s.direction.replace("_", " ") + (s.blending ? " (blending)" : "")
      : "–";
    if (!formSet && typeof s.alpha === "number" && !s.blending) {
      setField("alpha", s.alpha); setField("kn", s.kn); setField("wave_speed", s.wave_speed);
      $("direction").value = s.direction;
      formSet = true;
    }
    const tb = $("table").tBodies[0];
    const rows = (s.joints || []).map((j, i) => "<tr><td>" + (i + 1) + "</td><td>" + j.id + "</td><td>" +
      fmt(j.goal, 3) + "</td><td>" + fmt(j.pos, 3) + "</td><td>" + fmt(j.speed, 2) + "</td><td>" +
      fmt(j.load, 3) + "</td><td>" + (j.err === null || j.err === undefined ? "–" : j.err) + "</td></tr>");
    tb.innerHTML = rows.join("");
    updateControls();
  }
  // The head lift the loop holds (GET /api/state's head_lift), as a badge beside the state.
  function showLift(h) {
    const b = $("liftstate");
    const st = h && h.state ? h.state : "down";
    b.dataset.lift = st;
    stats.lift = st;
    if (st === "down") { b.hidden = true; b.textContent = ""; return; }
    const n = h.links + " link" + (h.links === 1 ? "" : "s");
    const at = typeof h.angle_deg === "number" ? " at " + h.angle_deg.toFixed(0) + "°" : "";
    b.textContent = st === "lifted" ? "HEAD LIFTED " + n + at
      : st === "lifting" ? "HEAD LIFTING " + n + at + " (held from t = " + fmt(h.t_end, 2) + " s)"
      : "HEAD LOWERING (in the wave by t = " + fmt(h.t_end, 2) + " s)";
    b.hidden = false;
  }
  // Which controls work now: nothing while disconnected; after the run, nothing; Relax while a
  // fault is being handled and the process lives.
  function updateControls() {
    const s = lastState;
    const live = stats.connected && s && !over;
    const ended = !s || ENDED.includes(s.state);
    $("stop").disabled = !live || ended;
    $("relax").disabled = !live || (ended && s.state !== "fault");
    $("apply").disabled = !live || ended;
    for (const id of MANEUVER_BUTTONS) $(id).disabled = !live || ended;
    $("start").disabled = !live;
  }

  // --- controls ---
  for (const id of Object.keys(FIELDS)) {
    $(id).addEventListener("input", () => { $(id + "_n").value = Number($(id).value).toFixed(FIELDS[id].digits); });
    $(id + "_n").addEventListener("input", () => { $(id).value = $(id + "_n").value; });
  }
  // The form's values, or the words saying why one cannot be sent.
  function readForm() {
    const body = { direction: $("direction").value };
    for (const id of Object.keys(FIELDS)) {
      const f = FIELDS[id], raw = $(id + "_n").value.trim();
      const v = Number(raw);
      const u = f.unit ? " " + f.unit : "";
      if (raw === "" || !Number.isFinite(v)) return { error: f.name + ": \"" + raw + "\" is not a number" };
      if (v <= 0) return { error: f.name + " must be above 0 (got " + raw + u + ")" };
      if (typeof f.max === "number" && v > f.max + 1e-9) {
        return { error: f.name + " " + raw + u + " is above the limit " + f.max.toFixed(f.digits) + u + " (from this run's limits)" };
      }
      body[id] = v;
    }
    return { body };
  }
  let planning = false;
  $("gait").addEventListener("submit", async (e) => {
    e.preventDefault();
    if (planning) { answer("a change is still being planned: wait for its answer", "refused"); return; }
    if ($("apply").disabled) { answer("not sent: " + (stats.connected ? "the run is not in the gait" : "disconnected"), "refused"); return; }
    const f = readForm();
    if (f.error) { answer("not sent: " + f.error, "refused"); return; }
    planning = true;
    answer("planning…");
    const r = await post("/api/gait", f.body).finally(() => { planning = false; });
    if (r.status === 200) {
      answer("accepted: blending over " + r.body.ramp_s + " s from run time t = " + r.body.t0.toFixed(2) + " s", "accepted");
    } else if (r.status === 0) {
      answer(r.body.error, "refused");
    } else {
      answer((r.status === 422 ? "refused by the planner: " : "not changed (" + r.status + "): ") + r.body.error, "refused");
    }
  });
  async function control(path, what) {
    answer(what + ": sending…");
    const t0 = performance.now();
    const r = await post(path);
    stats.controlMs = performance.now() - t0;
    // When the request left the browser (a browser's connections all taken would hold it here).
    const sent = performance.getEntriesByType("resource").filter((e) => e.name.endsWith(path)).pop();
    stats.controlSentMs = sent && sent.requestStart >= t0 ? sent.requestStart - t0 : null;
    if (r.status === 200) answer(what + ": " + (r.body.applied ? "taken by the loop" : "queued for the loop"), "accepted");
    else answer(what + ": " + (r.status ? "(" + r.status + ") " : "") + r.body.error, "refused");
  }
  // --- manoeuvres: POST /api/maneuver, the answer said as it came (200: what blends in and
  // when; 409, 422, 501: the server's own words, which name the limit and the most links, the
  // widest gap or the tallest step) ---
  const MANEUVER_BUTTONS = ["lift", "lower", "gap", "step"];
  // A field's number, or the words saying why it cannot be sent.
  function num(id, name, rule) {
    const e = $(id), raw = e.value.trim(), v = Number(raw);
    // A number input the browser could not read shows "" (validity.badInput).
    if (raw === "" || !Number.isFinite(v)) {
      return { error: name + ": " + (e.validity && e.validity.badInput ? "what was typed is not a number" : raw === "" ? "empty: give a number" : "\"" + raw + "\" is not a number") };
    }
    const why = rule(v);
    return why ? { error: name + " " + why + " (got " + raw + ")" } : { v };
  }
  const WHAT = { lift_head: "lift head", lower_head: "lower head", cross_gap: "cross gap", climb_step: "climb step" };
  let maneuvering = false;
  async function maneuver(kind, fields) {
    const what = WHAT[kind];
    if (maneuvering) { answer(what + ": not sent: the previous manoeuvre is still being planned", "refused"); return; }
    if (!stats.connected || !lastState || over) { answer(what + ": not sent: " + (stats.connected ? "the run is over" : "disconnected"), "refused"); return; }
    const body = { kind };
    for (const [key, f] of Object.entries(fields)) {
      if (f.error) { answer(what + ": not sent: " + f.error, "refused"); return; }
      if (f.v !== undefined) body[key] = f.v;
    }
    maneuvering = true;
    answer(what + ": planning…");
    const r = await post("/api/maneuver", body).finally(() => { maneuvering = false; });
    stats.lastManeuver = { kind, status: r.status, body: r.body };
    if (r.status === 200) {
      const b = r.body, t0 = typeof b.t0 === "number" ? b.t0 : null, ramp = typeof b.ramp_s === "number" ? b.ramp_s : null;
      const when = t0 !== null && ramp !== null ? " from run time t = " + t0.toFixed(2) + " s over " + ramp.toFixed(2) + " s" : "";
      const end = t0 !== null && ramp !== null ? (t0 + ramp).toFixed(2) : "?";
      let text = what + " accepted: ";
      if (b.kind === "lift_head") text += (b.links || body.links) + " links blend in" + when + ", held from t = " + end + " s";
      else if (b.kind === "lower_head") text += "the head blends back into the wave" + when + ", in the wave by t = " + end + " s";
      else if (typeof b.at_m === "number") {
        // A crossing: where the feature is and where the loop's odometry has the head now.
        text += "the crossing blends in" + when + ", the " + (b.kind === "cross_gap" ? "gap" : "step") + " at " +
          b.at_m.toFixed(2) + " m from the head's start (the head estimated at " + (typeof b.head_m === "number" ? b.head_m.toFixed(2) : "?") +
          " m), done by t = " + (typeof b.end_s === "number" ? b.end_s.toFixed(2) : "?") + " s";
      } else text += "it blends in" + when;
      answer(text, "accepted");
    } else if (r.status === 0) {
      answer(what + ": " + r.body.error, "refused");
    } else {
      const lead = { 409: "not now", 422: "refused by the planner", 501: "planned, not run (no crossing.stride: the loop cannot tell where the head is)" }[r.status] || "not done";
      const msg = r.body.error || "no message";
      // The planner's refusal names itself ("cross_gap refused by the planner: ..."): said once.
      answer(what + " (" + r.status + ") " + (msg.includes("refused by the planner") ? "" : lead + ": ") + msg, "refused");
    }
  }
  $("lift").addEventListener("click", () => {
    const most = Number($("lift_links").max) || 8;
    const links = num("lift_links", "links", (v) => (Number.isInteger(v) && v >= 1 && v <= most ? null : "must be a whole number 1.." + most));
    const rawAngle = $("lift_angle").value.trim();
    const maxDeg = typeof jrange === "number" ? jrange * 180 / Math.PI : 90;
    const angle = rawAngle === "" ? {} : num("lift_angle", "angle", (v) => (v > 0 && v <= maxDeg + 1e-9 ? null : "must be in (0, " + maxDeg.toFixed(1) + "] °"));
    maneuver("lift_head", { links, angle_deg: angle });
  });
  $("lower").addEventListener("click", () => maneuver("lower_head", {}));
  $("gap").addEventListener("click", () => maneuver("cross_gap", {
    ahead_m: num("gap_ahead", "ahead", (v) => (v > 0 ? null : "must be above 0 m")),
    width_m: num("gap_width", "width", (v) => (v > 0 ? null : "must be above 0 m")),
  }));
  $("step").addEventListener("click", () => maneuver("climb_step", {
    ahead_m: num("step_ahead", "ahead", (v) => (v > 0 ? null : "must be above 0 m")),
    height_m: num("step_height", "height", (v) => (v !== 0 ? null : "must not be 0 m (+ up, − down)")),
  }));

  $("stop").addEventListener("click", () => control("/api/stop", "stop"));
  $("relax").addEventListener("click", () => control("/api/relax", "relax"));
  $("start").addEventListener("click", () => control("/api/start", "start"));

  // --- plot tools: pause, window, export of what is on screen ---
  $("pause").addEventListener("click", () => {
    paused = !paused;
    $("pause").textContent = paused ? "Resume" : "Pause";
    if (!paused && posPlot) draw();
  });
  $("window").addEventListener("change", () => { windowS = Number($("window").value); if (posPlot) { posPlot.setData(posData()); loadPlot.setData(loadData()); } });
  function download(name, blob) {
    const a = document.createElement("a");
    a.href = URL.createObjectURL(blob);
    a.download = name;
    document.body.append(a);
    a.click();
    setTimeout(() => { URL.revokeObjectURL(a.href); a.remove(); }, 1000);
  }
  const stamp = () => "snake3-" + (runId || "run") + "-" + new Date().toISOString().replace(/[:.]/g, "-");
  // The plots' data as drawn (the window, the joints shown), one row a sample.
  function visibleCsv() {
    const d = posPlot ? posPlot.data : [[]];
    const l = loadPlot ? loadPlot.data : [[]];
    const head = ["t"];
    for (let j = 0; j < joints; j++) if (shown[j]) head.push("goal" + (j + 1), "pos" + (j + 1), "load" + (j + 1));
    const lines = [head.join(",")];
    for (let i = 0; i < d[0].length; i++) {
      const row = [d[0][i]];
      for (let j = 0; j < joints; j++) {
        if (!shown[j]) continue;
        row.push(d[1 + 2 * j][i], d[2 + 2 * j][i], l[1 + j][i]);
      }
      lines.push(row.map((v) => (v === null || v === undefined ? "" : v)).join(","));
    }
    return lines.join("\n") + "\n";
  }
  window.snake3.visibleCsv = visibleCsv;
  $("csv").addEventListener("click", () => download(stamp() + ".csv", new Blob([visibleCsv()], { type: "text/csv" })));
  $("png").addEventListener("click", () => {
    const parts = [...document.querySelectorAll("#side, #pos canvas, #load canvas")];
    const w = Math.max(...parts.map((c) => c.width)), h = parts.reduce((a, c) => a + c.height, 0);
    const out = document.createElement("canvas");
    out.width = w; out.height = h;
    const g = out.getContext("2d");
    g.fillStyle = "#fff"; g.fillRect(0, 0, w, h);
    let y = 0;
    for (const c of parts) { g.drawImage(c, 0, y); y += c.height; }
    out.toBlob((b) => download(stamp() + ".png", b), "image/png");
  });
  updateControls();
})();
