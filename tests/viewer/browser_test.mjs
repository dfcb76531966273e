// Browser test of the live viewer: starts `fovea run --http 127.0.0.1:0` on a built-in
// scene, opens the page in headless Debian chromium (playwright-core, system browser), checks
// that images and plots update, pauses, changes controls and sees them acknowledged and in
// effect, steps, resumes, and saves a screenshot. Every wait is bounded.
//
// node browser_test.mjs --fovea BUILD/apps/fovea --work DIR [--chromium /usr/bin/chromium]
// (DIR holds node_modules/playwright-core; the screenshot is written to DIR/viewer.png)
import { spawn } from 'node:child_process';
import { createRequire } from 'node:module';
import { existsSync } from 'node:fs';
import path from 'node:path';

const args = Object.fromEntries(
  process.argv.slice(2).reduce((acc, a, i, all) => (a.startsWith('--') ? [...acc, [a.slice(2), all[i + 1]]] : acc), []),
);
const fovea = args.fovea;
const work = args.work;
const chromiumPath = args.chromium || process.env.CHROMIUM || '/usr/bin/chromium';
const fail = (msg) => {
  console.error('viewer.browser: FAIL: ' + msg);
  process.exitCode = 1;
  throw new Error(msg);
};
if (!fovea || !existsSync(fovea)) fail(`no fovea binary at '${fovea}' (--fovea)`);
if (!work || !existsSync(path.join(work, 'node_modules', 'playwright-core'))) {
  fail(`playwright-core is not installed in '${work}/node_modules' (run npm ci there)`);
}
if (!existsSync(chromiumPath)) fail(`no chromium at ${chromiumPath}: apt-get install -y chromium`);
const require = createRequire(path.resolve(work, 'package.json'));
const { chromium } = require('playwright-core');

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const watchdog = setTimeout(() => {
  console.error('viewer.browser: FAIL: the whole test took more than 150 s');
  process.exit(1);
}, 150000);

function check(cond, msg) {
  if (!cond) fail(msg);
  console.log('ok   ' + msg);
}

// ---- the loop with its viewer ----------------------------------------------------------------
const child = spawn(fovea, ['run', 'robot-crossing', '--http', '127.0.0.1:0', '--paused', '--realtime',
  '--quiet', '--frames', '1500'], { stdio: ['ignore', 'pipe', 'pipe'] });
let childOut = '';
child.stderr.on('data', (d) => process.stderr.write('fovea: ' + d));
const url = await new Promise((resolve, reject) => {
  const t = setTimeout(() => reject(new Error('fovea printed no viewer address within 20 s')), 20000);
  child.stdout.on('data', (d) => {
    childOut += d;
    const m = /viewer: (http:\/\/127\.0\.0\.1:(\d+)\/)/.exec(childOut);
    if (m) { clearTimeout(t); resolve(m[1]); }
  });
  child.on('exit', (code) => reject(new Error(`fovea exited early (${code}): ${childOut}`)));
}).catch((e) => fail(e.message));
console.log('viewer at ' + url);

let browser;
try {
  browser = await chromium.launch({ executablePath: chromiumPath, headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage'], timeout: 30000 });
  const page = await browser.newPage({ viewport: { width: 1880, height: 1320 } });
  page.setDefaultTimeout(20000);
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  const requests = [];
  page.on('request', (r) => requests.push(r.url()));

  const latestFrame = () => page.evaluate(() => window.foveaViewer.last.latest_frame);
  await page.goto(url, { waitUntil: 'load' });
  check((await page.title()) === 'fovea live viewer', 'the page loads from fovea itself');

  // ---- started paused: nothing runs until the page says so -------------------------------
  await page.waitForFunction(() => window.foveaViewer.last && window.foveaViewer.last.control.paused);
  check((await page.textContent('#state')) === 'paused', 'the loop waits, paused, for the page');
  await page.click('#resume');
  await page.waitForFunction(() => window.foveaViewer.acks.some((a) => a.ok && /running/.test(a.message)));

  // ---- updates ---------------------------------------------------------------------------
  await page.waitForFunction(() => window.foveaViewer.snapshots >= 5 && window.foveaViewer.last.uniform && window.foveaViewer.last.zoomed);
  const frameA = await latestFrame();
  await sleep(600);
  const frameB = await latestFrame();
  check(frameB > frameA, `the frame counter increases (${frameA} -> ${frameB})`);

  const litPixels = (id) => page.evaluate((id) => {
    const c = document.getElementById(id);
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let lit = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] + d[i + 1] + d[i + 2] > 30) ++lit;
    return lit / (d.length / 4);
  }, id);
  for (const id of ['c-urange', 'c-uint', 'c-zrange', 'c-zint', 'c-plan', 'c-times']) {
    const share = await litPixels(id);
    check(share > 0.02, `canvas ${id} is drawn (${(100 * share).toFixed(1)}% of pixels lit)`);
  }
  // The saliency panel: wait until the robot is found (a region of interest), then the
  // increase plot gets points.
  await page.waitForFunction(() => window.foveaViewer.last.salient && window.foveaViewer.last.increase_achieved != null &&
    window.foveaViewer.last.latest_frame >= 34, null, { timeout: 30000 });
  check(await litPixels('c-sal') > 0.01, 'the saliency panel shows a region of interest');
  check(await litPixels('c-inc') > 0.005, 'the frame-rate increase plot is drawn');

  // ---- pause: the loop stops, the server keeps answering ----------------------------------
  await page.click('#pause');
  await page.waitForFunction(() => window.foveaViewer.acks.some((a) => a.ok && /paused/.test(a.message)));
  await page.waitForFunction(() => window.foveaViewer.last.control.paused);
  const pausedAt = await latestFrame();
  await sleep(700);
  check(await latestFrame() === pausedAt, `pause holds the loop at frame ${pausedAt}`);
  await page.waitForFunction((f) => document.getElementById('frame').textContent === String(f), pausedAt);
  check(true, `the page shows frame ${pausedAt}`);
  const missing = await page.evaluate(async () => (await fetch('/etc/passwd')).status);
  check(missing === 404, 'while paused the server still answers (404 for a path not its own)');

  // Screenshot while a region of interest is on screen.
  await page.screenshot({ path: path.join(work, 'viewer.png'), fullPage: true });

  // ---- a bad value is refused with the field's name ---------------------------------------
  const badId = await page.evaluate(() => window.foveaViewer.send({ type: 'set', threshold: 5 }));
  await page.waitForFunction((id) => window.foveaViewer.acks.some((a) => a.ack === id), badId);
  const bad = await page.evaluate((id) => window.foveaViewer.acks.find((a) => a.ack === id), badId);
  check(!bad.ok && /planner\.wta\.threshold/.test(bad.message), `threshold 5 is refused: "${bad.message}"`);

  // ---- controls: heuristics off, threshold 0.5 --------------------------------------------
  await page.uncheck('#heuristics');
  await page.fill('#threshold', '0.5');
  await page.click('#apply');
  await page.waitForFunction(() => window.foveaViewer.acks.some((a) => a.ok && /in effect from frame/.test(a.message)));
  const ack = await page.evaluate(() => window.foveaViewer.acks.find((a) => a.ok && /in effect/.test(a.message)));
  check(ack.frame === pausedAt + 1, `the change is acknowledged for the next frame (${ack.frame})`);

  // One step: exactly one more frame, processed with the new settings.
  await page.click('#step');
  await page.waitForFunction((f) => window.foveaViewer.last.latest_frame === f, ack.frame);
  const c = await page.evaluate(() => window.foveaViewer.last.control);
  check(c.heuristics === false && c.threshold === 0.5 && c.since_frame === ack.frame,
    `frame ${ack.frame} ran with heuristics off and threshold 0.5 (since frame ${c.since_frame})`);
  check(/no heuristics/.test(await page.textContent('#in-effect')), 'the page shows the settings in effect');
  await sleep(400);
  check(await latestFrame() === ack.frame, 'one step runs one frame only');

  // ---- resume ------------------------------------------------------------------------------
  await page.click('#resume');
  await page.waitForFunction((f) => window.foveaViewer.last.latest_frame > f + 3 && !window.foveaViewer.last.control.paused, ack.frame);
  check(true, 'resume runs the loop again');

  const drawError = await page.evaluate(() => window.foveaViewer.error);
  check(errors.length === 0 && !drawError, `no errors in the page (${errors.join('; ')}${drawError || ''})`);
  const origin = new URL(url).origin;
  check(requests.every((r) => r.startsWith(origin) || r.startsWith('ws://127.0.0.1')),
    'the page loads nothing from anywhere but fovea');
  console.log('viewer.browser: PASS (screenshot ' + path.join(work, 'viewer.png') + ')');
} catch (e) {
  process.exitCode = 1;
  if (!String(e.message).startsWith('viewer.browser')) console.error('viewer.browser: FAIL: ' + (e.stack || e));
} finally {
  if (browser) await browser.close().catch(() => {});
  child.kill('SIGTERM');
  clearTimeout(watchdog);
}
