// One telemetry stream per browser, shared by all its tabs (a SharedWorker): a browser opens at
// most six connections to one host, so a stream a tab would leave the seventh tab, and the
// tabs' Stop and Relax, waiting. The worker holds /api/telemetry (samples, the state at 4 Hz,
// the run's end) and hands every event to every tab; it reconnects by itself after an error,
// a 503 or a new run on the same port. A tab that cannot have a SharedWorker runs the same
// code in its own page (console.js, `startStream`).
"use strict";
function startStream(emit) {
  let es = null, timer = null, lastState = null;
  function open() {
    timer = null;
    es = new EventSource("/api/telemetry");
    es.onopen = () => emit({ type: "open" });
    es.onmessage = (e) => emit({ type: "sample", data: e.data });
    es.addEventListener("state", (e) => { lastState = e.data; emit({ type: "state", data: e.data }); });
    es.addEventListener("end", (e) => {
      lastState = e.data;
      emit({ type: "end", data: e.data });
      es.close();
      retry(1000);  // a new run on the same port is picked up
    });
    es.onerror = () => {
      emit({ type: "error" });
      // A refused answer (503) or a closed stream: the browser gives up; so do not we.
      if (es.readyState === EventSource.CLOSED) retry(1000);
    };
  }
  function retry(ms) {
    if (es) es.close();
    if (!timer) timer = setTimeout(open, ms);
  }
  open();
  return { last: () => lastState, reconnect: () => retry(0) };
}
if (typeof SharedWorkerGlobalScope !== "undefined" && self instanceof SharedWorkerGlobalScope) {
  const ports = new Set();
  const stream = startStream((m) => { for (const p of ports) p.postMessage(m); });
  self.onconnect = (e) => {
    const port = e.ports[0];
    ports.add(port);
    port.onmessage = (m) => {
      if (m.data === "bye") ports.delete(port);
      if (m.data === "reconnect") stream.reconnect();
    };
    const s = stream.last();
    if (s) port.postMessage({ type: "state", data: s });
  };
}
