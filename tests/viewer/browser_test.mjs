// Browser test of the live viewer: starts `fovea run --http 127.0.0.1:0` on a built-in
// scene, opens the page in headless Debian chromium (playwright-core, system browser), checks
// that images and plots update, pauses, changes controls and sees them acknowledged and in
// effect, steps, resumes, and saves a screenshot. Then the same on a range sequence whose field
// is centred 4.75 deg down: the band, the region of interest and the plan's lines are drawn
// where the field puts them, not centred on 0. Every wait is bounded.
//
// node browser_test.mjs --fovea BUILD/apps/fovea --work DIR [--chromium /usr/bin/chromium]
// (DIR holds node_modules/playwright-core; the screenshots are written to DIR/viewer.png and
// DIR/viewer_off_centre.png)
import { spawn, spawnSync } from 'node:child_process';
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
  console.error('viewer.browser: FAIL: the whole test took more than 200 s');
  process.exit(1);
}, 200000);

function check(cond, msg) {
  if (!cond) fail(msg);
  console.log('ok   ' + msg);
}

// ---- the loop with its viewer ----------------------------------------------------------------
const children = [];
async function startViewer(source) {
  const child = spawn(fovea, ['run', source, '--http', '127.0.0.1:0', '--paused', '--realtime',
    '--quiet', '--frames', '1500'], { stdio: ['ignore', 'pipe', 'pipe'] });
  children.push(child);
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
  return url;
}
const url = await startViewer('robot-crossing');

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

  // ---- an off-centre field: 90 x 40 deg centred 4.75 deg down (-24.75 .. +15.25 deg) ------
  const fieldTop = 15.25, fieldBottom = -24.75, fieldV = 40;
  const seq = path.join(work, 'off-centre');
  const exported = spawnSync(fovea, ['export', 'robot-crossing', seq, '--frames', '80', '--width', '183',
    '--height', '81', '--fov-v', String(fieldV), '--el-center', '-4.75', '--overwrite'], { encoding: 'utf8' });
  check(exported.status === 0, `fovea export writes the off-centre sequence (${(exported.stdout + exported.stderr).trim()})`);
  const offUrl = await startViewer(seq);
  const off = await browser.newPage({ viewport: { width: 1880, height: 1320 } });
  off.setDefaultTimeout(20000);
  off.on('pageerror', (e) => errors.push(String(e)));
  await off.goto(offUrl, { waitUntil: 'load' });
  await off.waitForFunction(() => window.foveaViewer.last && window.foveaViewer.last.control.paused);
  const m0 = await off.evaluate(() => window.foveaViewer.last);
  const rad = Math.PI / 180;
  check(Math.abs(m0.el_center_rad / rad + 4.75) < 1e-6 && Math.abs(m0.fov_v_rad / rad - fieldV) < 1e-6,
    `the snapshot carries the field (centre ${(m0.el_center_rad / rad).toFixed(2)} deg, ${(m0.fov_v_rad / rad).toFixed(1)} deg tall)`);
  await off.click('#resume');
  await off.waitForFunction(() => window.foveaViewer.last.salient && window.foveaViewer.last.regions.length > 0 &&
    window.foveaViewer.last.latest_frame >= 20, null, { timeout: 30000 });
  await off.click('#pause');
  await off.waitForFunction(() => window.foveaViewer.last.control.paused);
  // The newest snapshot may not be salient: step until the drawn one is.
  for (let i = 0; i < 12 && !(await off.evaluate(() => window.foveaViewer.last.salient)); ++i) {
    const f = await off.evaluate(() => window.foveaViewer.last.latest_frame);
    await off.click('#step');
    await off.waitForFunction((f) => window.foveaViewer.last.latest_frame > f, f);
  }
  await sleep(400);  // the page draws at most every 80 ms: the newest snapshot is on screen
  const shown = await off.evaluate(() => window.foveaViewer.drawn.meta);
  check(shown.salient, `a region of interest is on screen (frame ${shown.latest_frame})`);
  await off.screenshot({ path: path.join(work, 'viewer_off_centre.png'), fullPage: true });

  // Rows of a canvas (within columns x0..x1) holding the cyan of the band and plan lines.
  const cyanRows = (id, x0, x1) => off.evaluate(([id, x0, x1]) => {
    const c = document.getElementById(id);
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    const rows = [];
    for (let y = 0; y < c.height; ++y) {
      let n = 0;
      for (let x = x0; x < x1; ++x) {
        const i = 4 * (y * c.width + x);
        if (d[i] < 60 && d[i + 1] > 220 && d[i + 2] > 220) ++n;
      }
      if (n > 0) rows.push(y);
    }
    return rows;
  }, [id, x0, x1]);
  const near = (rows, y, tol) => rows.some((r) => Math.abs(r - y) <= tol);

  // Saliency panel (900 x 320 map): the band's edges at (top - el) / fov_v of its height.
  const [top, bottom] = shown.regions[0].map((r) => r / rad);
  const salRows = await cyanRows('c-sal', 0, 900);
  const yOf = (el) => ((fieldTop - el) / fieldV) * 320;
  const yCentred = (el) => ((fieldV / 2 - el) / fieldV) * 320;  // as if centred on 0
  check(near(salRows, yOf(top), 2) && near(salRows, yOf(bottom), 2),
    `the band ${top.toFixed(1)}..${bottom.toFixed(1)} deg is drawn at rows ${yOf(top).toFixed(0)}..${yOf(bottom).toFixed(0)} of the saliency panel`);
  check(!near(salRows, yCentred(top), 2) || !near(salRows, yCentred(bottom), 2),
    'and not where a field centred on 0 would put it');

  // Plan plot (box 34..512 x 8..300): the plan's lines on an elevation axis spanning the field.
  const plan = await off.evaluate(() => {
    const p = window.foveaViewer.drawn.sections.PELV;
    return p ? Array.from(p.data, (r) => (r * 180) / Math.PI) : [];
  });
  check(Array.isArray(plan) && plan.length > 0, `the page drew a plan of ${plan && plan.length} lines`);
  const fy = (el) => 8 + 292 - ((el - fieldBottom) / fieldV) * 292;
  const planRows = await cyanRows('c-plan', 35, 511);
  const hi = Math.max(...plan), lo = Math.min(...plan);
  check(planRows.length > 0 && Math.abs(Math.min(...planRows) - (fy(hi) - 3)) <= 3 &&
    Math.abs(Math.max(...planRows) - (fy(lo) + 3)) <= 3,
    `the plan's lines ${hi.toFixed(1)}..${lo.toFixed(1)} deg are drawn at rows ${(fy(hi)).toFixed(0)}..${fy(lo).toFixed(0)} of the plan plot (drawn: ${Math.min(...planRows)}..${Math.max(...planRows)})`);
  const offError = await off.evaluate(() => window.foveaViewer.error);
  check(errors.length === 0 && !offError, `no errors in the off-centre page (${errors.join('; ')}${offError || ''})`);
  console.log('viewer.browser: PASS (screenshot ' + path.join(work, 'viewer.png') + ')');
} catch (e) {
  process.exitCode = 1;
  if (!String(e.message).startsWith('viewer.browser')) console.error('viewer.browser: FAIL: ' + (e.stack || e));
} finally {
  if (browser) await browser.close().catch(() => {});
  for (const child of children) child.kill('SIGTERM');
  clearTimeout(watchdog);
}
