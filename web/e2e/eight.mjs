// Eight participants at once in headless Chromium, each page flown by the scripted expert
// (the test option `pilot=expert`) through the short protocol, against one `mbsc serve` that
// is killed (SIGKILL) and started again on its port once every page has sent trials:
//   node web/e2e/eight.mjs --mbsc target/release/mbsc --page web/dist
// Then `mbsc report --in` on what the server kept must read eight participants, and each
// participant's trials must be there once each, none missing. Not in CI (it takes minutes of
// software rendering); docs/online.md gives its last result.
import { chromium } from 'playwright-core';
import { arg, launchChromium, progress, sleep, startServer as serve } from './serve.mjs';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

const mbsc = arg('mbsc', 'target/release/mbsc');
const pageDir = arg('page', 'web/dist');
const n = Number(arg('participants', '8'));
const root = path.resolve(path.dirname(new URL(import.meta.url).pathname), '..', '..');
const STUDY = 'eight-study-key-0123456789';
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'mbsc-eight-'));
const data = path.join(tmp, 'data');
const studyFile = path.join(tmp, 'study.ron');
// Small windows (eight pages render at once): the device check's limits lowered to match.
fs.writeFileSync(studyFile, `(study_key: "${STUDY}", experimenter_key: "eight-experimenter-key-0123",
  max_participants: 100, device: (min_width: 320, min_height: 200, min_fps: 0.0),
  scene: Some("${path.join(root, 'scenes/online-test.ron')}"), test_options: true)`);
const t0 = Date.now();
const log = (...a) => console.log(`eight [${((Date.now() - t0) / 1000).toFixed(0)} s]`, ...a);

const startServer = port => serve({ mbsc, study: studyFile, data, page: pageDir, port });

const trialsOf = (id, part) => {
  const f = path.join(data, 'sessions', id, part, 'trials.csv');
  return fs.existsSync(f) ? fs.readFileSync(f, 'utf8').trim().split('\n').slice(1).filter(Boolean) : [];
};

let server = await startServer(0);
const port = server.port;
log(`mbsc serve on ${port}; recording under ${data}`);
const browser = await launchChromium(chromium);
const ids = Array.from({ length: n }, (_, i) => `E${String(i + 1).padStart(2, '0')}`);
const pages = [];
for (const id of ids) {
  const ctx = await browser.newContext({ viewport: { width: 640, height: 360 } });
  const page = await ctx.newPage();
  page.on('pageerror', e => log(`${id}: page error ${e}`));
  await page.goto(`http://127.0.0.1:${port}/?PROLIFIC_PID=${id}&study=${STUDY}&pilot=expert`);
  // Past the device check (no consent in this study) to full screen's click.
  await page.click('#go', { timeout: 60000 });
  pages.push({ id, page, done: false });
}
let restarted = false;
let failed = null;
try {
  for (;;) {
    for (const p of pages.filter(p => !p.done)) {
      const s = await progress(p.page);
      if (s?.refused) throw new Error(`${p.id} refused: ${s.refused}`);
      if (s?.screen === 'notice' && !s.finished) await p.page.keyboard.press('Enter');
      if (s?.done) { p.done = true; log(`${p.id} finished: ${s.trials} trials`); }
    }
    if (!restarted && ids.every(id => trialsOf(id, 'intro').length >= 2)) {
      server.child.kill('SIGKILL');
      await sleep(300);
      server = await startServer(port);
      restarted = true;
      log('the server was killed and started again, mid-study');
    }
    if (pages.every(p => p.done)) break;
    if (Date.now() - t0 > 3600 * 1000) throw new Error('not finished in an hour');
    await sleep(500);
  }
  if (!restarted) throw new Error('every page finished before the restart');
  // Each participant's trials once each, none missing; the report reads all of them.
  for (const id of ids) {
    const numbers = ['intro', 'nonlinear'].flatMap(part => trialsOf(id, part).map(l => Number(l.split(',')[0])));
    const sorted = [...numbers].sort((a, b) => a - b);
    if (sorted.some((t, i) => t !== i)) throw new Error(`${id}: trials ${sorted}`);
  }
  const report = path.join(tmp, 'report');
  execFileSync(mbsc, ['report', '--in', path.join(data, 'sessions'), '--out', report], { stdio: 'inherit' });
  const stats = JSON.parse(fs.readFileSync(path.join(report, 'stats.json'), 'utf8'));
  if (stats.participants !== n) throw new Error(`the report read ${stats.participants} participants`);
  console.log(`eight: ok: ${n} participants at once, the server restarted mid-study, each trial once; mbsc report read ${stats.participants} (${((Date.now() - t0) / 1000).toFixed(0)} s; ${data})`);
} catch (e) {
  failed = e;
  console.log(`eight: FAILED: ${e.message}`);
} finally {
  await browser.close();
  server.child.kill();
}
process.exit(failed ? 1 : 0);
