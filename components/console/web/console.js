// nsteer operator console page. Receives the state pushed on /api/stream (Server-Sent Events,
// ~20 Hz), fetches a frame from /api/image when its seq changes, draws the tracker overlay and the plots on canvases, and sends
// commands to /api/command. No external resources: everything is served by the console.
// Every text from the network goes through textContent, never innerHTML.
'use strict';

// Everything below starts after the page's first paint (which has the newest frame, inline in
// the page): on a machine short of CPU each of this script's tasks can take hundreds of ms, and
// run before that paint they delayed it (README.md, "The first live frame").
const startConsole = () => {
  const POLL_MS = 50;
  const SLOW_RENDER_MS = 200;  // plots and the health table: 5 Hz is plenty and keeps the page light
  const LINK_TIMEOUT_MS = 1000;
  const $ = (id) => document.getElementById(id);
  const clientId = Array.from(crypto.getRandomValues(new Uint8Array(8)), (b) => b.toString(16).padStart(2, '0')).join('');

  // Measured on the page (read by the browser test): state updates and frames per second.
  const stats = { stateHz: 0, imageHz: 0, states: 0, frames: 0, phase: null, lastStateAt: 0, tokenRequired: false,
    fetchMs: 0, renderMs: 0, overlaySame: 0, overlayDiffer: 0, overlayNone: 0 };
  window.nsteerStats = stats;
  // When (ms after navigation started) this script started its work (after the first paint) and
  // the first frame was drawn: how much of the time to the first frame is the browser's own
  // (loading the page) and how much the console's.
  stats.scriptMs = performance.now();
  stats.firstFrameMs = null;
  // The first frame's way, ms after navigation start: request sent, headers in, body in, decoded.
  stats.firstImage = null;
  stats.firstStateMs = null;
  // The first frame on screen: the browser's paint time of the page's <img> (Element Timing), or
  // the next animation frame after the first frame was drawn on the canvas, whichever is first.
  stats.firstFrameShownMs = null;
  stats.firstFrameShownBy = null;
  const firstFrameShown = (ms, by) => {
    if (stats.firstFrameShownMs !== null && stats.firstFrameShownMs <= ms) return;  // the earlier one
    stats.firstFrameShownMs = ms;
    stats.firstFrameShownBy = by;
  };
  const firstFrameDrawn = () => {
    stats.firstFrameMs = performance.now();
    requestAnimationFrame(() => firstFrameShown(performance.now(), 'canvas'));
  };
  try {
    new PerformanceObserver((list) => {
      for (const e of list.getEntries()) {
        if (e.identifier === 'first-frame' && e.renderTime > 0) firstFrameShown(e.renderTime, 'img');
      }
    }).observe({ type: 'element', buffered: true });
  } catch (err) { /* no Element Timing: the canvas's time */ }
  const stateTimes = [];
  const frameTimes = [];
  const rate = (times, now) => {
    while (times.length && now - times[0] > 2000) times.shift();
    return times.length > 1 ? (times.length - 1) / ((times[times.length - 1] - times[0]) / 1000) : 0;
  };

  let state = null;
  let bitmap = null;
  let shownImageSeq = -1;
  // The target each frame is shown with, from the state that announced the frame (the console
  // pairs them by stamp): the frame on the canvas may be older than the latest state.
  const overlays = new Map();
  let drawnKey = '';
  let lastEventId = 0;
  let eventsInFlight = false;
  let slowRenderAt = 0;

  const fmt = (v, scale, digits, unit) =>
    v === null || v === undefined || !Number.isFinite(v) ? '—' : (v * scale).toFixed(digits) + (unit ? ' ' + unit : '');
  const setText = (id, text) => { const e = $(id); if (e.textContent !== text) e.textContent = text; };

  // ---- commands -------------------------------------------------------------------------
  const tokenInput = $('token');
  tokenInput.value = sessionStorage.getItem('nsteer-token') || '';
  tokenInput.addEventListener('change', () => sessionStorage.setItem('nsteer-token', tokenInput.value));

  let statusTimer = null;
  function showCommandStatus(ok, text) {
    const e = $('cmd-status');
    e.className = ok ? 'ok' : 'err';
    e.textContent = text;
    clearTimeout(statusTimer);
    statusTimer = setTimeout(() => { e.className = ''; }, ok ? 2500 : 6000);
  }

  async function send(command) {
    const body = { command };
    if (command === 'RECORD_START' && $('rec-name').value.trim()) body.argument = $('rec-name').value.trim();
    const headers = { 'Content-Type': 'application/json' };
    const token = tokenInput.value.trim();
    if (token) headers.Authorization = 'Bearer ' + token;
    try {
      const r = await fetch('/api/command', { method: 'POST', headers, body: JSON.stringify(body), cache: 'no-store' });
      const reply = await r.json().catch(() => ({}));
      if (r.status === 202) showCommandStatus(true, command + ' sent');
      else showCommandStatus(false, command + ' refused (' + r.status + '): ' + (reply.error || r.statusText));
    } catch (err) {
      showCommandStatus(false, command + ' NOT sent: console unreachable');
    }
  }

  for (const b of document.querySelectorAll('button[data-command]')) {
    b.addEventListener('click', () => send(b.dataset.command));
  }
  // Escape always stops. Space stops too (and never presses a focused START), except while
  // typing in a text field.
  document.addEventListener('keydown', (ev) => {
    const typing = ev.target instanceof HTMLInputElement;
    if (ev.key === 'Escape' || (ev.key === ' ' && !typing)) {
      ev.preventDefault();
      ev.stopPropagation();
      if (!ev.repeat) send('STOP');
    }
  }, true);
  document.addEventListener('keyup', (ev) => {
    if (ev.key === ' ' && !(ev.target instanceof HTMLInputElement)) ev.preventDefault();
  }, true);
  $('btn-stop').focus();

  // ---- image and overlay ------------------------------------------------------------------
  // Up to two frame requests in flight (as for the state); a frame older than the one shown is dropped.
  let imagesInFlight = 0;
  let requestedImageSeq = -1;
  async function fetchImage(seq) {
    imagesInFlight++;
    requestedImageSeq = seq;
    const way = stats.firstFrameMs === null ? { seq, fetchMs: performance.now() } : null;
    try {
      // That frame while the console keeps it; seq < 0: the one the console shows now.
      const r = await fetch(seq < 0 ? '/api/image' : '/api/image?seq=' + seq, { cache: 'no-store' });
      if (way) way.headersMs = performance.now();
      if (r.ok) {
        const got = Number(r.headers.get('X-Image-Seq'));
        const blob = await r.blob();
        if (way) way.bodyMs = performance.now();
        const b = await createImageBitmap(blob);
        if (way) way.decodedMs = performance.now();
        if (got > shownImageSeq || got + 1000 < shownImageSeq) {  // newer, or the imager restarted
          if (bitmap) bitmap.close();
          bitmap = b;
          shownImageSeq = got;
          stats.frames++;
          frameTimes.push(performance.now());
          if (stats.firstFrameMs === null) {
            firstFrameDrawn();
            stats.firstImage = way;
          }
        } else {
          b.close();
        }
      }
    } catch (err) { /* next state poll retries */ }
    imagesInFlight--;
    drawImage();
  }

  // The first frame comes with the page (its <img>, inline in the page's response with its seq
  // in data-seq, shown by the browser before this script runs): drawn on the canvas as soon as
  // both are there, without a request of its own, with the overlay of that seq once a state has
  // brought it. Should the <img> have been /api/image instead (no frame when the page was
  // served, or a page without the seq), it shows without an overlay until the first state names
  // a frame, which then replaces it.
  let firstFrameWaiting = true;
  async function showFirstFrame() {
    const img = $('first-frame');
    if (!firstFrameWaiting || !img.complete || img.naturalWidth === 0) return;
    firstFrameWaiting = false;
    const seq = /^\d+$/.test(img.dataset.seq || '') ? Number(img.dataset.seq) : null;
    const way = { seq, source: 'img', loadedMs: performance.now() };
    const rt = performance.getEntriesByName(img.src)[0];  // its request, as for a fetch
    if (rt) Object.assign(way, { fetchMs: rt.startTime, headersMs: rt.responseStart, bodyMs: rt.responseEnd });
    try {
      const b = await createImageBitmap(img);
      way.decodedMs = performance.now();
      if (bitmap || stats.firstFrameMs !== null) {
        b.close();  // a fetched frame was first
      } else {
        bitmap = b;
        if (seq !== null) shownImageSeq = seq;
        drawnKey = '';  // the canvas may show "no frame" under the same key (seq -1)
        stats.frames++;
        frameTimes.push(performance.now());
        firstFrameDrawn();
        stats.firstImage = way;
      }
    } catch (err) { /* the states name the next frame */ }
    img.remove();
    drawImage();
  }
  $('first-frame').addEventListener('load', showFirstFrame);
  // No frame yet (404) or a failed request: as before the <img>, one request of its own.
  const firstFrameFailed = () => {
    if (!firstFrameWaiting) return;
    firstFrameWaiting = false;
    $('first-frame').remove();
    $('image').hidden = false;
    fetchImage(-1);
  };
  $('first-frame').addEventListener('error', firstFrameFailed);

  function drawImage() {
    const canvas = $('image');
    const ctx = canvas.getContext('2d');
    const t = overlays.get(shownImageSeq) || null;
    const key = shownImageSeq + '/' + (t ? t.seq + ':' + t.valid + ':' + t.same_frame : '-');
    if (key === drawnKey) return;
    drawnKey = key;
    showOverlayInfo(t);
    if (bitmap) {
      if (canvas.hidden) {  // the canvas takes the <img>'s place
        canvas.hidden = false;
        const img = $('first-frame');
        if (img) img.remove();
      }
      if (canvas.width !== bitmap.width || canvas.height !== bitmap.height) {
        canvas.width = bitmap.width;
        canvas.height = bitmap.height;
      }
      ctx.drawImage(bitmap, 0, 0);
    } else {
      ctx.fillStyle = '#000';
      ctx.fillRect(0, 0, canvas.width, canvas.height);
    }
    if (!t) return;
    // An overlay found in another frame is drawn faint: it is not where the target is in this one.
    ctx.save();
    ctx.globalAlpha = t.same_frame ? 1.0 : 0.4;
    const lw = Math.max(1, canvas.width / 320);
    const [cu, cv] = t.center_px;
    ctx.lineWidth = lw;
    ctx.strokeStyle = 'rgba(80, 200, 255, 0.45)';
    ctx.beginPath();
    for (const [u, v] of t.rays_end_px) { ctx.moveTo(cu, cv); ctx.lineTo(u, v); }
    ctx.stroke();
    t.edges_px.forEach(([u, v], i) => {
      ctx.fillStyle = t.edge_inlier[i] === false ? '#ff4040' : '#40ff70';
      ctx.beginPath();
      ctx.arc(u, v, 2 * lw, 0, 2 * Math.PI);
      ctx.fill();
    });
    ctx.strokeStyle = t.valid ? '#ffd400' : '#ff3030';
    ctx.lineWidth = 2 * lw;
    ctx.setLineDash(t.valid ? [] : [6 * lw, 4 * lw]);
    ctx.beginPath();
    ctx.arc(cu, cv, Math.max(t.radius_px, 1), 0, 2 * Math.PI);
    ctx.stroke();
    ctx.setLineDash([]);
    ctx.beginPath();
    ctx.moveTo(cu - 4 * lw, cv); ctx.lineTo(cu + 4 * lw, cv);
    ctx.moveTo(cu, cv - 4 * lw); ctx.lineTo(cu, cv + 4 * lw);
    ctx.stroke();
    ctx.restore();
  }

  function showOverlayInfo(t) {
    const e = $('overlay-info');
    if (!bitmap) { e.className = 'overlay-info'; e.textContent = ''; return; }
    if (!t && shownImageSeq < 0) {
      e.className = 'overlay-info';
      e.textContent = 'first frame: the overlay comes with the next one';
    } else if (!t) {
      e.className = 'overlay-info';
      e.textContent = 'no imaging/target for this frame';
      stats.overlayNone++;
    } else if (t.same_frame) {
      e.className = 'overlay-info same';
      e.textContent = 'overlay of this frame (stamps match)';
      stats.overlaySame++;
    } else {
      const dt = t.frame_offset_s;
      e.className = 'overlay-info differ';
      e.textContent = 'overlay NOT of this frame: found in a frame ' +
        (dt === null ? '?' : Math.abs(dt * 1000).toFixed(0) + ' ms ' + (dt < 0 ? 'older' : 'newer'));
      stats.overlayDiffer++;
    }
  }

  // ---- plots --------------------------------------------------------------------------------
  function drawPlot(canvas, points, windowS, scale, unit, color) {
    const ctx = canvas.getContext('2d');
    const W = canvas.width, H = canvas.height, L = 46, R = 8, T = 8, B = 22;
    ctx.fillStyle = '#0f1216';
    ctx.fillRect(0, 0, W, H);
    const values = points.map((p) => p[1] * scale).filter(Number.isFinite);
    let lo = values.length ? Math.min(0, ...values) : 0;
    let hi = values.length ? Math.max(...values) : 1;
    if (hi - lo < 1e-9) hi = lo + 1;
    const pad = 0.08 * (hi - lo);
    hi += pad;
    if (lo < 0) lo -= pad;
    const x = (t) => L + (W - L - R) * (t + windowS) / windowS;
    const y = (v) => T + (H - T - B) * (1 - (v - lo) / (hi - lo));
    ctx.strokeStyle = '#2a3038';
    ctx.fillStyle = '#8a94a0';
    ctx.font = '11px system-ui, sans-serif';
    ctx.lineWidth = 1;
    const step = niceStep((hi - lo) / 4);
    for (let v = Math.ceil(lo / step) * step; v <= hi; v += step) {
      ctx.beginPath(); ctx.moveTo(L, y(v)); ctx.lineTo(W - R, y(v)); ctx.stroke();
      ctx.textAlign = 'right';
      ctx.fillText(v.toFixed(step < 1 ? Math.ceil(-Math.log10(step)) : 0), L - 4, y(v) + 4);
    }
    const tStep = niceStep(windowS / 6);
    for (let t = 0; t >= -windowS; t -= tStep) {
      ctx.beginPath(); ctx.moveTo(x(t), T); ctx.lineTo(x(t), H - B); ctx.stroke();
      ctx.textAlign = 'center';
      ctx.fillText(t === 0 ? 'now' : t.toFixed(0) + ' s', x(t), H - 6);
    }
    ctx.save();
    ctx.translate(11, T + (H - T - B) / 2);
    ctx.rotate(-Math.PI / 2);
    ctx.textAlign = 'center';
    ctx.fillText(unit, 0, 0);
    ctx.restore();
    ctx.strokeStyle = color;
    ctx.lineWidth = 2;
    ctx.beginPath();
    let started = false;
    for (const [t, v] of points) {
      if (!Number.isFinite(v)) { started = false; continue; }
      if (started) ctx.lineTo(x(t), y(v * scale)); else ctx.moveTo(x(t), y(v * scale));
      started = true;
    }
    ctx.stroke();
  }
  function niceStep(raw) {
    const p = Math.pow(10, Math.floor(Math.log10(raw || 1)));
    const m = raw / p;
    return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
  }

  // ---- tables ------------------------------------------------------------------------------
  function renderHealth(rows) {
    const body = $('health').tBodies[0];
    while (body.rows.length > rows.length) body.deleteRow(-1);
    rows.forEach((h, i) => {
      const tr = body.rows[i] || body.insertRow();
      while (tr.cells.length < 6) tr.insertCell();
      tr.className = h.stale ? 'stale' : h.state === 'fault' ? 'fault' : h.state === 'degraded' ? 'degraded' : '';
      tr.dataset.node = h.node;
      const cells = [h.node, h.component + (h.backend ? ' (' + h.backend + ')' : ''), h.host,
        h.stale ? 'STALE' : h.state + (h.detail ? ': ' + h.detail : ''),
        fmt(h.last_seen_s, 1, 1, 's ago'), fmt(h.rate_hz, 1, 1, 'Hz')];
      cells.forEach((c, k) => { if (tr.cells[k].textContent !== c) tr.cells[k].textContent = c; });
      tr.cells[4].className = tr.cells[5].className = 'num';
    });
  }

  async function fetchEvents() {
    eventsInFlight = true;
    try {
      const r = await fetch('/api/events?since=' + lastEventId, { cache: 'no-store' });
      if (r.ok) {
        const doc = await r.json();
        const body = $('events').tBodies[0];
        for (const e of doc.events) {
          const tr = body.insertRow(0);
          tr.className = e.severity;
          const d = new Date(e.stamp / 1e6);
          const cells = [d.toISOString().substring(11, 23), e.severity, e.node, e.text];
          cells.forEach((c) => { tr.insertCell().textContent = c; });
          tr.cells[0].className = 'time';
          lastEventId = Math.max(lastEventId, e.id);
        }
        while (body.rows.length > 200) body.deleteRow(-1);
        if (doc.last_id < lastEventId) lastEventId = doc.last_id;  // console restarted
      }
    } catch (err) { /* retried on the next state */ }
    eventsInFlight = false;
  }

  // ---- state --------------------------------------------------------------------------------
  function render(s) {
    const st = s.status;
    const phase = st ? st.phase : '—';
    const pe = $('phase');
    setText('phase', phase);
    pe.className = 'badge phase p-' + phase;
    stats.phase = st ? st.phase : null;
    setText('phase-reason', st && st.reason ? st.reason : '');
    setText('status-age', st ? 'status ' + fmt(st.age_s, 1000, 0, 'ms old') : 'no control/status');
    setText('v-zt', st ? fmt(st.z_t, 1000, 1, 'mm') : '—');
    setText('v-lat', st ? fmt(st.lateral_distance, 1000, 2, 'mm') : '—');
    setText('v-theta', st ? fmt(st.theta, 180 / Math.PI, 2, '°') : '—');
    setText('v-sigma', st ? fmt(st.sigma, 180 / Math.PI, 1, '°') : '—');
    setText('v-depth', st ? fmt(st.depth, 1000, 1, 'mm') : '—');
    setText('v-flat', s.wrench ? fmt(s.wrench.f_lat, 1000, 1, 'mN') : st ? fmt(st.f_lat, 1000, 1, 'mN (controller)') : '—');
    setText('v-cycle', st ? fmt(st.cycle_time, 1000, 2, 'ms') : '—');
    const est = s.estimate;
    setText('v-distance', est && est.distance_to_target !== null ? fmt(est.distance_to_target, 1000, 2, 'mm') : '—');
    setText('v-estimator', est ? (est.valid ? 'valid, ' + est.updates + ' updates' : 'INVALID ' + est.reason) : '—');

    const tasks = $('tasks').tBodies[0];
    const list = st ? st.tasks : [];
    while (tasks.rows.length > list.length) tasks.deleteRow(-1);
    list.forEach(([name, value], i) => {
      const tr = tasks.rows[i] || tasks.insertRow();
      while (tr.cells.length < 2) tr.insertCell();
      tr.cells[0].className = 'name';
      if (tr.cells[0].textContent !== name) tr.cells[0].textContent = name;
      tr.cells[1].textContent = fmt(value, 1, 4, '');
    });

    const t = s.target;
    const tr = $('tracking');
    if (!t) { tr.className = 'tracking'; tr.textContent = 'no imaging/target'; }
    else if (t.valid) {
      tr.className = 'tracking valid';
      tr.textContent = 'TRACKING  confidence ' + t.confidence.toFixed(2) + '  r = ' + fmt(t.radius, 1000, 2, 'mm');
    } else {
      tr.className = 'tracking lost';
      tr.textContent = 'LOST' + (t.reason ? ': ' + t.reason : '') + '  (' + t.frames_below_threshold + ' frames)';
    }
    const im = s.image;
    setText('image-info', im ? im.width + '×' + im.height + ' px, seq ' + im.seq + ', ' + fmt(im.rate_hz, 1, 1, 'Hz') +
      ', ' + fmt(im.age_s, 1000, 0, 'ms old') : 'no imaging/us_image');

    const now = performance.now();
    if (now - slowRenderAt >= SLOW_RENDER_MS) {
      slowRenderAt = now;
      const w = s.series.window_s;
      drawPlot($('plot-force'), s.series.f_lat, w, 1000, 'mN', '#ff9f40');
      setText('force-source', s.series.f_lat_source);
      drawPlot($('plot-distance'), s.series.lateral_distance, w, 1000, 'mm', '#4fc3f7');
      renderHealth(s.health);
    }
    $('token-box').hidden = !s.token_required;
    stats.tokenRequired = s.token_required;
    setText('stats', 'state ' + stats.stateHz.toFixed(1) + ' Hz · frames ' + stats.imageHz.toFixed(1) + ' Hz · commands ' +
      s.commands.accepted + ' accepted, ' + s.commands.refused + ' refused');
  }

  function setLink(ok, text) {
    const e = $('link');
    e.className = 'badge ' + (ok ? 'ok' : 'bad');
    setText('link', text);
  }

  // One state document arrived (from the stream or a poll): show it if it is newer than the one shown.
  let shownNow = -Infinity;
  function onState(s) {
    const now = performance.now();
    stats.lastStateAt = now;
    if (stats.firstStateMs === null) stats.firstStateMs = now;
    if (!(s.now > shownNow)) return;
    shownNow = s.now;
    state = s;
    if (s.image) {
      overlays.set(s.image.seq, s.target);
      for (const k of overlays.keys()) { if (overlays.size <= 32) break; overlays.delete(k); }
    }
    stats.states++;
    stateTimes.push(now);
    stats.stateHz = rate(stateTimes, now);
    stats.imageHz = rate(frameTimes, now);
    render(state);
    stats.renderMs = 0.9 * stats.renderMs + 0.1 * (performance.now() - now);
    setLink(true, 'live');
    if (state.image && state.image.seq !== shownImageSeq && state.image.seq !== requestedImageSeq && imagesInFlight < 2) {
      fetchImage(state.image.seq);
    }
    else drawImage();
    if (state.events_last_id !== lastEventId && !eventsInFlight) fetchEvents();
  }

  // The state is pushed by the console (Server-Sent Events on /api/stream, one document per
  // snapshot): no request per update. When the stream is refused (503: too many viewers) or
  // breaks for good, one poll of /api/state says why, and the stream is tried again.
  async function poll() {
    const started = performance.now();
    try {
      const r = await fetch('/api/state?client=' + clientId, { cache: 'no-store' });
      if (r.ok) {
        const s = await r.json();
        stats.fetchMs = 0.9 * stats.fetchMs + 0.1 * (performance.now() - started);
        onState(s);
      } else {
        const reply = await r.json().catch(() => ({}));
        setLink(false, r.status + ' ' + (reply.error || r.statusText));
      }
    } catch (err) {
      setLink(false, 'console unreachable');
    }
  }
  stats.transport = 'stream';
  function openStream() {
    const source = new EventSource('/api/stream?client=' + clientId);
    source.onmessage = (ev) => {
      let s;
      try { s = JSON.parse(ev.data); } catch (err) { return; }
      onState(s);
    };
    source.onerror = () => {
      if (source.readyState !== EventSource.CLOSED) return;  // the browser reconnects by itself
      source.close();
      poll();
      setTimeout(openStream, 2000);
    };
  }
  setInterval(() => {
    if (stats.lastStateAt > 0 && performance.now() - stats.lastStateAt > LINK_TIMEOUT_MS) setLink(false, 'NO DATA — connection lost');
  }, POLL_MS);
  // The newest frame at once (the page's <img>, requested with the page), without waiting for
  // the first state to name one; that state's frame follows with its overlay.
  if ($('first-frame').complete && $('first-frame').naturalWidth === 0) firstFrameFailed();  // failed before this script ran
  else showFirstFrame();
  openStream();
};
{
  let started = false;
  const start = () => {
    if (started) return;
    started = true;
    startConsole();
  };
  requestAnimationFrame(() => setTimeout(start, 0));  // after the next frame is painted
  setTimeout(start, 200);  // a page opened in the background paints no frames
}
