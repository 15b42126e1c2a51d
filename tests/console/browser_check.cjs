// Drives the console page in Debian's headless chromium (playwright-core, no browser download)
// and prints one line "RESULT {json}" with what it saw; console_browser_test.cpp judges it.
// Usage: node browser_check.cjs URL TOKEN ARTIFACT_DIR
'use strict';

const fs = require('fs');
const os = require('os');
const path = require('path');
const { chromium } = require('playwright-core');

const [url, token, outDir] = process.argv.slice(2);
const result = { errors: [] };
const done = (code) => {
  console.log('RESULT ' + JSON.stringify(result));
  process.exit(code);
};

(async () => {
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'nsteer-console-chromium-'));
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
  const page = context.pages()[0] || await context.newPage();
  page.on('pageerror', (err) => result.errors.push('pageerror: ' + err.message));
  page.on('console', (msg) => {
    // Refused commands are part of the test; the browser logs their status as an error.
    if (msg.type() === 'error' && !/status of 40[13]/.test(msg.text())) result.errors.push('console: ' + msg.text());
  });
  const stats = () => page.evaluate(() => Object.assign({}, window.nsteerStats));
  const phase = () => page.textContent('#phase');
  try {
    const t0 = Date.now();
    await page.goto(url, { waitUntil: 'domcontentloaded' });
    await page.waitForFunction(() => window.nsteerStats && window.nsteerStats.frames >= 1, null, { timeout: 5000 });
    result.live_frame_ms = Date.now() - t0;
    const first = await stats();
    result.page_script_ms = first.scriptMs;  // after navigation start: the page's script ran
    result.page_first_frame_ms = first.firstFrameMs;  // ... and drew the first frame
    // The frame really is on the canvas: mean grey level of its pixels.
    result.image_mean = await page.evaluate(() => {
      const c = document.getElementById('image');
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let s = 0;
      for (let i = 0; i < d.length; i += 4) s += d[i];
      return s / (d.length / 4);
    });
    result.canvas_size = await page.evaluate(() => [document.getElementById('image').width, document.getElementById('image').height]);
    await page.waitForFunction(() => document.getElementById('phase').textContent === 'IDLE', null, { timeout: 3000 });
    result.first_phase = await phase();

    // Token on: a command without it is refused, and the page says so.
    result.token_box_visible = await page.isVisible('#token');
    await page.click('#btn-start');
    await page.waitForFunction(() => /refused/.test(document.getElementById('cmd-status').textContent), null, { timeout: 3000 });
    result.refused_text = await page.textContent('#cmd-status');
    result.refused_status = Number((/refused \((\d+)\)/.exec(result.refused_text) || [])[1]);
    await page.waitForTimeout(300);
    result.phase_after_refused = await phase();

    await page.fill('#token', token);
    await page.click('#btn-start');
    const tStart = Date.now();
    await page.waitForFunction(() => document.getElementById('phase').textContent === 'INSERT', null, { timeout: 3000 });
    result.insert_ms = Date.now() - tStart;
    result.insert_seen = true;

    // Streaming: state rate measured by the page over 3 s.
    const s0 = await stats();
    const w0 = Date.now();
    await page.waitForSelector('#health tr.stale[data-node="em_tracker"]', { timeout: 8000 });
    result.stale_highlighted = true;
    result.stale_row = await page.textContent('#health tr.stale');
    result.fresh_rows = await page.$$eval('#health tbody tr:not(.stale)', (rows) => rows.length);
    const waitMore = 3000 - (Date.now() - w0);
    if (waitMore > 0) await page.waitForTimeout(waitMore);
    const s1 = await stats();
    result.state_updates_per_s = (s1.states - s0.states) / ((Date.now() - w0) / 1000);
    result.frames_per_s = (s1.frames - s0.frames) / ((Date.now() - w0) / 1000);
    result.state_hz_page = s1.stateHz;
    result.fetch_ms = s1.fetchMs;
    result.render_ms = s1.renderMs;
    result.overlay_same = s1.overlaySame;
    result.overlay_differ = s1.overlayDiffer;
    result.overlay_text = await page.textContent('#overlay-info');
    result.tracking_text = await page.textContent('#tracking');
    result.events_rows = await page.$$eval('#events tbody tr', (rows) => rows.length);
    result.distance_text = await page.textContent('#v-distance');
    await page.screenshot({ path: path.join(outDir, 'console.png') });

    // STOP from the keyboard, focus in the token field.
    await page.focus('#token');
    result.stop_pressed_ms = Date.now();
    await page.keyboard.press('Escape');
    await page.waitForFunction(() => document.getElementById('phase').textContent === 'STOP', null, { timeout: 3000 });
    result.page_stop_ms = Date.now() - result.stop_pressed_ms;

    // STOP stays on screen wherever the page is scrolled.
    await page.evaluate(() => window.scrollTo(0, document.body.scrollHeight));
    await page.waitForTimeout(200);
    const box = await page.locator('#btn-stop').boundingBox();
    result.stop_box = box;
    result.stop_visible_after_scroll = !!box && box.y >= 0 && box.y + box.height <= 900 && await page.isVisible('#btn-stop');
    await page.evaluate(() => window.scrollTo(0, 0));
    await page.waitForTimeout(300);
    await page.screenshot({ path: path.join(outDir, 'console-stopped.png') });
    result.ok = true;
  } catch (err) {
    result.failure = String(err && err.message || err).split('\n')[0];
    try { await page.screenshot({ path: path.join(outDir, 'console-failure.png') }); } catch (e) { /* best effort */ }
  }
  await context.close();
  fs.rmSync(profile, { recursive: true, force: true });
  done(result.ok ? 0 : 1);
})();
