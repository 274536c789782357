// The snake3 operator console: telemetry over Server-Sent Events (/api/telemetry) into uPlot
// plots and a side view of the body, the state polled from /api/state, and the controls
// (POST /api/start, /api/stop, /api/relax, /api/gait with the bearer token).
"use strict";
(function () {
  const WINDOW_S = 10;  // plots scroll over the last 10 s
  const COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
                  "#7f7f7f", "#bcbd22", "#17becf"];
  const $ = (id) => document.getElementById(id);
  // For scripts (the browser test) and the curious: what the page has seen and drawn.
  const stats = (window.snake3 = { samples: 0, draws: 0, state: null, lastAnswer: null });

  // --- token: #token=... in the URL (kept in this browser), or typed in ---
  const tokenInput = $("token");
  const fromHash = new URLSearchParams(location.hash.slice(1)).get("token");
  if (fromHash) localStorage.setItem("snake3-token", fromHash);
  tokenInput.value = localStorage.getItem("snake3-token") || "";
  tokenInput.addEventListener("change", () => localStorage.setItem("snake3-token", tokenInput.value));

  async function post(path, body) {
    const r = await fetch(path, {
      method: "POST",
      headers: { "Authorization": "Bearer " + tokenInput.value, "Content-Type": "application/json" },
      body: JSON.stringify(body || {}),
    });
    let j = {};
    try { j = await r.json(); } catch (e) { j = { error: "HTTP " + r.status }; }
    return { status: r.status, body: j };
  }

  // --- plots ---
  let joints = 0, posPlot = null, loadPlot = null, xs = [], cols = {}, extra = {}, tmax = 1.5;
  const width = () => Math.max(300, $("pos").parentElement.clientWidth - 20);

  function makePlots(n) {
    joints = n;
    xs = [];
    cols = { goal: [], pos: [], load: [] };
    for (let j = 0; j < n; j++) { cols.goal.push([]); cols.pos.push([]); cols.load.push([]); }
    const base = (title) => ({
      width: width(), height: 180, legend: { show: true, live: false },
      scales: { x: { time: false } }, axes: [{ label: "t (s)" }, { label: title }],
      cursor: { show: false },
    });
    const ps = [{}];
    for (let j = 0; j < n; j++) {
      ps.push({ label: "goal " + (j + 1), stroke: COLORS[j % 10], dash: [5, 4], width: 1 });
      ps.push({ label: "pos " + (j + 1), stroke: COLORS[j % 10], width: 1.5 });
    }
    posPlot = new uPlot(Object.assign(base("rad"), { series: ps }), posData(), $("pos"));
    const ls = [{}];
    for (let j = 0; j < n; j++) ls.push({ label: "load " + (j + 1), stroke: COLORS[j % 10], width: 1.5 });
    ls.push({ label: "+limit", stroke: "#c0262d", dash: [8, 4], width: 2 });
    ls.push({ label: "−limit", stroke: "#c0262d", dash: [8, 4], width: 2 });
    loadPlot = new uPlot(Object.assign(base("N·m"), { series: ls }), loadData(), $("load"));
    window.addEventListener("resize", () => {
      posPlot.setSize({ width: width(), height: 180 });
      loadPlot.setSize({ width: width(), height: 180 });
    });
  }
  function posData() {
    const d = [xs];
    for (let j = 0; j < joints; j++) { d.push(cols.goal[j]); d.push(cols.pos[j]); }
    return d;
  }
  function loadData() {
    const d = [xs];
    for (let j = 0; j < joints; j++) d.push(cols.load[j]);
    d.push(xs.map(() => tmax));
    d.push(xs.map(() => -tmax));
    return d;
  }

  let latest = null, dirty = false, comTrace = [], com0 = null;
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
    while (xs.length > 1 && xs[xs.length - 1] - xs[0] > WINDOW_S) {
      xs.shift();
      for (const k of ["goal", "pos", "load"]) for (const c of cols[k]) c.shift();
    }
    if (typeof s.com_x_m === "number") {
      if (com0 === null) com0 = s.com_x_m;
      comTrace.push([s.com_x_m, s.com_z_m]);
      if (comTrace.length > 2000) comTrace.shift();
    }
    if (!dirty) { dirty = true; requestAnimationFrame(draw); }
  }
  function draw() {
    dirty = false;
    if (!posPlot) return;
    posPlot.setData(posData());
    loadPlot.setData(loadData());
    drawBody();
    stats.draws++;
  }

  // --- side view: the links from the present joint angles (forward kinematics of the chain,
  // drawn with the head-to-tail chord level and the lowest point on the floor) ---
  let links = [];
  function drawBody() {
    const cv = $("side"), g = cv.getContext("2d");
    g.clearRect(0, 0, cv.width, cv.height);
    if (!latest || links.length !== joints + 1) return;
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
    const [hx, hy] = pts[0], [tx, ty] = pts[pts.length - 1];
    const rot = -Math.atan2(ty - hy, tx - hx);
    const body = pts.map(([x, y]) => [x * Math.cos(rot) - y * Math.sin(rot),
                                      x * Math.sin(rot) + y * Math.cos(rot)]);
    const minY = Math.min(...body.map((p) => p[1]));
    const total = links.reduce((a, b) => a + b, 0);
    const scale = (cv.width - 120) / total;
    const floor = cv.height - 30;
    // Head on the right: head first is to the right.
    const X = (x) => cv.width - 60 - x * scale, Y = (y) => floor - (y - minY) * scale;
    g.strokeStyle = "#9aa1ad"; g.lineWidth = 1;
    g.beginPath(); g.moveTo(20, floor); g.lineTo(cv.width - 20, floor); g.stroke();
    g.strokeStyle = "#1d2330"; g.lineWidth = 6; g.lineCap = "round"; g.lineJoin = "round";
    g.beginPath();
    body.forEach(([x, y], i) => (i ? g.lineTo(X(x), Y(y)) : g.moveTo(X(x), Y(y))));
    g.stroke();
    g.fillStyle = "#c98a12";
    for (let i = 1; i < body.length - 1; i++) { g.beginPath(); g.arc(X(body[i][0]), Y(body[i][1]), 4, 0, 7); g.fill(); }
    g.fillStyle = "#1f8a4c";
    g.beginPath(); g.arc(X(body[0][0]), Y(body[0][1]), 7, 0, 7); g.fill();
    g.fillStyle = "#1d2330"; g.font = "12px system-ui"; g.fillText("head", X(body[0][0]) - 12, Y(body[0][1]) - 12);
    if (comTrace.length > 1) {
      // The CoM's path (physics backend), in the same scale, around the body's centre.
      const [cx, cz] = comTrace[comTrace.length - 1];
      const mid = X(total / 2);
      g.strokeStyle = "#d62728"; g.lineWidth = 1.5; g.beginPath();
      comTrace.forEach(([x, z], i) => {
        const px = mid + (x - cx) * scale, py = floor - z * scale;
        i ? g.lineTo(px, py) : g.moveTo(px, py);
      });
      g.stroke();
      $("travel").textContent = "— CoM travelled " + ((cx - com0) * 1000).toFixed(1) + " mm";
      void cz;
    }
  }

  // --- telemetry stream ---
  function connect() {
    const es = new EventSource("/api/telemetry");
    es.onopen = () => { $("conn").textContent = "live"; };
    es.onmessage = (e) => onSample(JSON.parse(e.data));
    es.addEventListener("end", (e) => {
      showState(JSON.parse(e.data));
      $("conn").textContent = "run over";
      es.close();
      poll();
    });
    es.onerror = () => { $("conn").textContent = "reconnecting…"; };
  }

  // --- state ---
  const fmt = (v, d) => (typeof v === "number" ? v.toFixed(d) : "–");
  let editing = false, slidersSet = false;
  function showState(s) {
    stats.state = s.state;
    const b = $("state");
    b.textContent = s.state + (s.waiting_for_start ? " (waiting for start)" : "") + (s.blending ? " (blending)" : "");
    b.dataset.state = s.state;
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
    $("start").hidden = !s.can_start;
    const over = s.final || ["holding", "relaxed", "fault", "done"].includes(s.state);
    for (const id of ["stop", "relax", "apply", "start"]) $(id).disabled = over;
    if (Array.isArray(s.link_length_m)) links = s.link_length_m;
    if (typeof s.max_torque_nm === "number") { tmax = s.max_torque_nm; $("tmax").textContent = tmax; }
    if (!editing && !slidersSet && typeof s.alpha === "number") {
      setField("alpha", s.alpha); setField("kn", s.kn); setField("wave_speed", s.wave_speed);
      $("direction").value = s.direction;
      slidersSet = true;
    }
    const tb = $("table").tBodies[0];
    const rows = (s.joints || []).map((j, i) => "<tr><td>" + (i + 1) + "</td><td>" + j.id + "</td><td>" +
      fmt(j.goal, 3) + "</td><td>" + fmt(j.pos, 3) + "</td><td>" + fmt(j.speed, 2) + "</td><td>" +
      fmt(j.load, 3) + "</td><td>" + (j.err === null ? "–" : j.err) + "</td></tr>");
    tb.innerHTML = rows.join("");
    return over;
  }
  let polling = null;
  async function poll() {
    try {
      const r = await fetch("/api/state", { cache: "no-store" });
      const s = await r.json();
      if (showState(s) && s.final && polling) { clearInterval(polling); polling = null; }
    } catch (e) {
      $("conn").textContent = "no answer (run over?)";
    }
  }

  // --- controls ---
  function setField(id, v) { $(id).value = v; $(id + "_n").value = v; }
  for (const id of ["alpha", "kn", "wave_speed"]) {
    $(id).addEventListener("input", () => { editing = true; $(id + "_n").value = $(id).value; });
    $(id + "_n").addEventListener("input", () => { editing = true; $(id).value = $(id + "_n").value; });
  }
  function answer(text, cls) {
    const a = $("answer");
    a.textContent = text;
    a.className = "answer " + (cls || "");
    stats.lastAnswer = text;
  }
  $("gait").addEventListener("submit", async (e) => {
    e.preventDefault();
    const body = {
      alpha: Number($("alpha_n").value), kn: Number($("kn_n").value),
      wave_speed: Number($("wave_speed_n").value), direction: $("direction").value,
    };
    answer("planning…");
    const r = await post("/api/gait", body);
    editing = false;
    if (r.status === 200) {
      answer("accepted: blending over " + r.body.ramp_s + " s from t = " + r.body.t0.toFixed(2) + " s", "accepted");
    } else {
      answer((r.status === 422 ? "refused by the planner: " : "not changed (" + r.status + "): ") + r.body.error, "refused");
      slidersSet = false;  // back to the gait in use
    }
  });
  $("stop").addEventListener("click", async () => {
    const r = await post("/api/stop");
    if (r.status !== 200) answer("stop: " + r.body.error, "refused");
  });
  $("relax").addEventListener("click", async () => {
    const r = await post("/api/relax");
    if (r.status !== 200) answer("relax: " + r.body.error, "refused");
  });
  $("start").addEventListener("click", async () => {
    const r = await post("/api/start");
    if (r.status !== 200) answer("start: " + r.body.error, "refused");
  });

  connect();
  poll();
  polling = setInterval(poll, 250);
})();
