// Drives the console page of the simulated system (console_sim_test.cpp launched it over DDS) in
// Debian's headless chromium (playwright-core, no browser download) and prints one line
// "RESULT {json}" with what it saw and when (wall-clock ms, Date.now(), to compare with the
// controller's control/status stamps); console_sim_test.cpp judges it.
// Usage: node console_sim_check.cjs URL_FILE TOKEN ARTIFACT_DIR STALE_NODE MIN_STREAM_S
// Chromium starts first (on a loaded machine that takes long); the console's URL is read from
// URL_FILE once the test writes it.
'use strict';

const fs = require('fs');
const os = require('os');
const path = require('path');
const { chromium } = require('playwright-core');

const [urlFile, token, outDir, staleNode, minStreamS] = process.argv.slice(2);
const result = { errors: [] };
const done = (code) => {
  console.log('RESULT ' + JSON.stringify(result));
  process.exit(code);
};
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const started = Date.now();
const step = (what) => console.error('STEP ' + ((Date.now() - started) / 1000).toFixed(1) + ' s: ' + what);

(async () => {
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'nsteer-console-sim-chromium-'));
  let context;
  try {
    context = await chromium.launchPersistentContext(profile, {
      executablePath: '/usr/bin/chromium',
      headless: true,
      viewport: { width: 1440, height: 900 },
      args: ['--no-sandbox', '--headless', '--disable-gpu', '--disable-background-networking', '--disable-component-update',
        '--disable-sync', '--no-first-run'],
    });
  } catch (err) {
    result.launch_error = String(err && err.message || err).split('\n')[0];
    done(3);
  }
  step('chromium started');
  const page = context.pages()[0] || await context.newPage();
  page.on('pageerror', (err) => result.errors.push('pageerror: ' + err.message));
  page.on('console', (msg) => {
    // The refused command is part of the test; the browser logs its status as an error.
    // A request that failed at the socket (the console's workers all busy on a loaded machine) is
    // retried by the page: counted, not an error of the page.
    if (msg.type() !== 'error' || /status of 401/.test(msg.text())) return;
    if (/Failed to load resource: net::/.test(msg.text())) result.network_failures = (result.network_failures || 0) + 1;
    else result.errors.push('console: ' + msg.text());
  });
  const stats = () => page.evaluate(() => Object.assign({}, window.nsteerStats));
  const phase = () => page.textContent('#phase');
  try {
    // The imager publishes a few seconds after the launch: wait for its first frame at the
    // console, then measure the page from navigation.
    let url = '';
    const ready = Date.now();
    while (!url) {
      try { url = fs.readFileSync(urlFile, 'utf8').trim(); } catch (e) { /* not yet */ }
      if (Date.now() - ready > 60000) throw new Error('no console URL in ' + urlFile + ' within 60 s');
      if (!url) await sleep(100);
    }
    step('console at ' + url);
    for (;;) {
      try {
        const r = await fetch(url + 'api/image');
        if (r.status === 200) break;
      } catch (e) { /* console not listening yet */ }
      if (Date.now() - ready > 60000) throw new Error('no frame at the console within 60 s');
      await sleep(100);
    }
    step('a frame at the console');
    // Where the time to the first frame goes, seen by chromium itself (devtools protocol): every
    // request of the first seconds, with when it was queued, connected, sent, answered, finished
    // (ms after the document's request; CDP's monotonic clock).
    const net = new Map();
    let navBase = null;
    const cdp = await context.newCDPSession(page);
    const rel = (t) => (navBase === null ? null : Math.round((t - navBase) * 10000) / 10);
    cdp.on('Network.requestWillBeSent', (e) => {
      if (navBase === null && e.type === 'Document') navBase = e.timestamp;
      const u = e.request.url.startsWith('data:') ? e.request.url.slice(0, 22) + '... (' + e.request.url.length + ' chars)' : e.request.url.replace(/^https?:\/\/[^/]+/, '');
      if (net.size < 40) net.set(e.requestId, { url: u, sent: rel(e.timestamp) });
    });
    cdp.on('Network.responseReceived', (e) => {
      const r = net.get(e.requestId);
      if (!r) return;
      r.response = rel(e.timestamp);
      const t = e.response.timing;
      if (t) {
        r.start = rel(t.requestTime);
        const at = (v) => (v >= 0 ? Math.round((t.requestTime - navBase) * 10000 + v * 10) / 10 : null);
        r.connect = at(t.connectStart);
        r.send = at(t.sendStart);
        r.headers = at(t.receiveHeadersEnd);
      }
    });
    cdp.on('Network.loadingFinished', (e) => { const r = net.get(e.requestId); if (r) r.finished = rel(e.timestamp); });
    cdp.on('Network.loadingFailed', (e) => { const r = net.get(e.requestId); if (r) r.failed = rel(e.timestamp) + ' ' + e.errorText; });
    await cdp.send('Network.enable');
    // The page's main thread: its long tasks (> 50 ms) and first paints, from navigation start.
    await page.addInitScript(() => {
      window.nsteerLongTasks = [];
      try {
        new PerformanceObserver((list) => {
          for (const e of list.getEntries()) window.nsteerLongTasks.push([Math.round(e.startTime), Math.round(e.duration)]);
        }).observe({ type: 'longtask', buffered: true });
      } catch (e) { /* not supported */ }
    });
    // NSTEER_CONSOLE_TRACE=FILE: chromium's own trace (every process, every thread; wall and
    // thread-CPU time of each task) from the navigation until the live frame, for
    // chrome://tracing or Perfetto; off by default.
    const traceFile = process.env.NSTEER_CONSOLE_TRACE;
    if (traceFile) {
      await cdp.send('Tracing.start', {
        transferMode: 'ReturnAsStream',
        traceConfig: {
          recordMode: 'recordUntilFull',
          includedCategories: ['toplevel', 'devtools.timeline', 'disabled-by-default-devtools.timeline', 'loading',
            'navigation', 'blink', 'blink.user_timing', 'v8', 'v8.execute', 'cc', 'renderer.scheduler', 'browser',
            'startup', 'ipc', 'mojom', 'net', 'netlog', 'content', 'disabled-by-default-toplevel.flow'],
        },
      });
    }
    const t0 = Date.now();
    await page.goto(url, { waitUntil: 'domcontentloaded' });
    // Polled with a plain evaluate. Either that or waitForFunction injects playwright's script
    // into the page, a main-thread task of 1.3-1.9 s on a starved renderer, right after the page's
    // script: so the frame is judged by the page's own clock below, not by when this loop sees it.
    for (;;) {
      const shown = await page.evaluate(() => (window.nsteerStats && window.nsteerStats.frames >= 1 ? window.nsteerStats.firstFrameShownMs : null)).catch(() => null);
      if (shown !== null) break;
      if (Date.now() - t0 > 20000) throw new Error('no live frame on the page within 20 s');
      await sleep(50);
    }
    result.harness_saw_frame_ms = Date.now() - t0;  // when this script noticed it
    const first = await stats();
    // The live frame: from the navigation request to the page showing the frame, i.e. the next
    // animation frame after it was drawn (the page's clock, performance.timeOrigin + ms, is this
    // machine's wall clock as Date.now()).
    // A frame on the canvas is on screen at the earliest at the page's first contentful paint
    // (the paint timing's presentation time): the animation frame after the drawing can come a
    // pipeline's time before it on a starved machine (one run: 1160 ms, first contentful paint
    // 1428 ms), so the later of the two is taken. The <img>'s Element Timing is its paint already.
    let fcp = null;
    for (const until = Date.now() + 5000; fcp === null && Date.now() < until;) {
      fcp = await page.evaluate(() => {
        const e = performance.getEntriesByName('first-contentful-paint')[0];
        return e ? e.startTime : null;
      });
      if (fcp === null) await sleep(50);
    }
    const shownMs = first.firstFrameShownBy === 'canvas' && fcp !== null ? Math.max(first.firstFrameShownMs, fcp) : first.firstFrameShownMs;
    const origin = await page.evaluate(() => performance.timeOrigin);
    result.navigation_start_ms = origin - t0;
    result.live_frame_ms = origin + shownMs - t0;
    result.page_first_contentful_paint_ms = fcp;
    result.page_first_frame_shown_ms = first.firstFrameShownMs;
    result.page_first_frame_shown_by = first.firstFrameShownBy;  // 'img' (the page's <img>, Element Timing) or 'canvas'
    result.page_script_ms = first.scriptMs;  // after navigation start: the page's script ran
    result.page_first_frame_ms = first.firstFrameMs;  // ... and drew the first frame
    result.page_first_state_ms = first.firstStateMs;
    result.page_first_image = first.firstImage;  // its fetch: sent, headers, body, decoded
    result.network = Array.from(net.values());
    result.page_long_tasks = await page.evaluate(() => window.nsteerLongTasks);
    result.page_paints = await page.evaluate(() => performance.getEntriesByType('paint').map((e) => [e.name, Math.round(e.startTime)]));
    await cdp.send('Network.disable');
    if (traceFile) {
      const complete = new Promise((resolve) => cdp.once('Tracing.tracingComplete', resolve));
      await cdp.send('Tracing.end');
      const { stream } = await complete;
      const chunks = [];
      for (;;) {
        const r = await cdp.send('IO.read', { handle: stream, size: 1 << 20 });
        chunks.push(r.base64Encoded ? Buffer.from(r.data, 'base64') : Buffer.from(r.data));
        if (r.eof) break;
      }
      await cdp.send('IO.close', { handle: stream });
      fs.writeFileSync(traceFile, Buffer.concat(chunks));
      result.trace_file = traceFile;
      result.trace_origin_ms = t0;
    }
    step('live frame on the page');
    const streamStart = Date.now();
    const s0 = await stats();
    result.stream_start_ms = streamStart;
    result.image_mean = await page.evaluate(() => {
      const c = document.getElementById('image');
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let s = 0;
      for (let i = 0; i < d.length; i += 4) s += d[i];
      return s / (d.length / 4);
    });
    result.canvas_size = await page.evaluate(() => [document.getElementById('image').width, document.getElementById('image').height]);
    // Every phase the page shows, in order, with the wall time it first showed it.
    await page.evaluate(() => {
      window.phasesSeen = [];
      const note = () => {
        const p = document.getElementById('phase').textContent;
        const last = window.phasesSeen[window.phasesSeen.length - 1];
        if (!last || last[0] !== p) window.phasesSeen.push([p, Date.now()]);
      };
      note();
      setInterval(note, 10);
    });

    // Token on: a command without it is refused (401), and the page says so.
    result.token_box_visible = await page.isVisible('#token');
    await page.click('#btn-start');
    await page.waitForFunction(() => /refused/.test(document.getElementById('cmd-status').textContent), null, { timeout: 10000 });
    result.refused_text = await page.textContent('#cmd-status');
    result.refused_status = Number((/refused \((\d+)\)/.exec(result.refused_text) || [])[1]);
    result.refused_ms = Date.now();
    step('refused without the token');

    // With the token, START from the page: the page must show the insertion start (INSERT).
    await page.fill('#token', token);
    result.start_clicked_ms = Date.now();
    await page.click('#btn-start');
    await page.waitForFunction(() => document.getElementById('phase').textContent === 'INSERT', null, { timeout: 30000 });
    result.insert_seen_ms = Date.now();
    step('INSERT on the page');

    // The node the test froze (SIGSTOP) is highlighted, the others are not.
    await page.waitForSelector('#health tr.stale[data-node="' + staleNode + '"]', { timeout: 10000 });
    result.stale_highlighted = true;
    step('stale row');
    result.stale_row = await page.textContent('#health tr.stale[data-node="' + staleNode + '"]');
    result.stale_rows = await page.$$eval('#health tbody tr.stale', (rows) => rows.map((r) => r.dataset.node));
    result.health_rows = await page.$$eval('#health tbody tr', (rows) => rows.length);

    // Keep streaming (state at the page's rate, every frame) during the insertion for at least
    // MIN_STREAM_S from the first frame and 2 s of INSERT, then STOP from the keyboard.
    const until = Math.max(result.insert_seen_ms + 2000, streamStart + 1000 * Number(minStreamS));
    while (Date.now() < until) await sleep(100);
    const s1 = await stats();
    result.stream_end_ms = Date.now();
    const window_s = (result.stream_end_ms - streamStart) / 1000;
    result.stream_s = window_s;
    result.state_updates_per_s = (s1.states - s0.states) / window_s;
    result.frames_per_s = (s1.frames - s0.frames) / window_s;
    result.fetch_ms = s1.fetchMs;
    result.render_ms = s1.renderMs;
    result.overlay_same = s1.overlaySame;
    result.overlay_differ = s1.overlayDiffer;
    result.overlay_none = s1.overlayNone;
    result.overlay_text = await page.textContent('#overlay-info');
    result.tracking_text = await page.textContent('#tracking');
    result.distance_text = await page.textContent('#v-distance');
    result.depth_text = await page.textContent('#v-depth');
    result.phase_before_stop = await phase();
    await page.screenshot({ path: path.join(outDir, 'console-sim.png') });

    await page.focus('#token');  // typing in a field: Escape still stops
    result.stop_pressed_ms = Date.now();
    await page.keyboard.press('Escape');
    await page.waitForFunction(() => document.getElementById('phase').textContent === 'STOP', null, { timeout: 10000 });
    result.page_stop_ms = Date.now() - result.stop_pressed_ms;
    step('STOP on the page');
    result.stop_status_text = await page.textContent('#cmd-status');
    result.phases_seen = await page.evaluate(() => window.phasesSeen);
    await page.waitForTimeout(500);
    await page.screenshot({ path: path.join(outDir, 'console-sim-stopped.png') });
    result.ok = true;
  } catch (err) {
    result.failure = String(err && err.message || err).split('\n')[0];
    try { result.phases_seen = await page.evaluate(() => window.phasesSeen); } catch (e) { /* best effort */ }
    try { await page.screenshot({ path: path.join(outDir, 'console-sim-failure.png') }); } catch (e) { /* best effort */ }
  }
  await context.close();
  fs.rmSync(profile, { recursive: true, force: true });
  done(result.ok ? 0 : 1);
})();
