// The web page, end to end, in headless Chromium against `mbsc serve` (docs/online.md):
//   node web/e2e/run.mjs --mbsc target/release/mbsc --page web/dist --out DIR
// It starts the server on a free port with the short test protocol (scenes/online-test.ron),
// then, in the browser:
//   1. W01 (1280x720, the keyboard): passes the notices with Enter, flies a training trial by
//      key presses, and checks its rows arrived in the native format;
//   2. closes the page mid-trial and checks the `aborted` row (the program ended);
//   3. reloads and checks the resume offer the native menu makes;
//   4. W02 (1920x1080, the test option `pilot=expert`): the whole protocol, to the end screen
//      and the completion link; then `mbsc rehearse` flies W02's protocol natively with the same
//      pilot, seed and scene, and compare.mjs sets the two side by side, number by number;
//   5. W03 (1280x720, a gamepad through the browser's Gamepad API): passes the notices with
//      the pad's A button and flies a training trial with its stick;
// and takes screenshots of each (DIR/*.png). It ends on one line: `e2e: ok ...` or the failure.
import { chromium } from 'playwright-core';
import { spawn, execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import readline from 'node:readline';
import { compareRecordings, summary } from './compare.mjs';

const arg = (name, def) => {
  const i = process.argv.indexOf(`--${name}`);
  return i > 0 ? process.argv[i + 1] : def;
};
const mbsc = arg('mbsc', 'target/release/mbsc');
const pageDir = arg('page', 'web/dist');
const out = arg('out', 'web/e2e/screenshots');
const root = path.resolve(path.dirname(new URL(import.meta.url).pathname), '..', '..');
fs.mkdirSync(out, { recursive: true });

const STUDY = 'e2e-study-key-0123456789';
const EXPERIMENTER = 'e2e-experimenter-key-0123456789';
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'mbsc-e2e-'));
const data = path.join(tmp, 'data');
const studyFile = path.join(tmp, 'study.ron');
const sceneFile = path.join(root, 'scenes/online-test.ron');
fs.writeFileSync(studyFile, `(
  study_key: "${STUDY}",
  experimenter_key: "${EXPERIMENTER}",
  completion_url: Some("https://example.org/complete?cc=E2E"),
  scene: Some("${sceneFile}"),
  test_options: true,
)`);

const t0 = Date.now();
const log = (...a) => console.log(`e2e [${((Date.now() - t0) / 1000).toFixed(1)} s]`, ...a);
const sleep = ms => new Promise(r => setTimeout(r, ms));

function startServer() {
  return new Promise((resolve, reject) => {
    const child = spawn(mbsc, ['serve', '--study', studyFile, '--data', data, '--page', pageDir,
      '--listen', '127.0.0.1:0'], { stdio: ['ignore', 'pipe', 'pipe'] });
    child.stderr.on('data', d => process.stderr.write(`server: ${d}`));
    const lines = readline.createInterface({ input: child.stdout });
    lines.on('line', l => {
      const m = l.match(/http:\/\/127\.0\.0\.1:(\d+)/);
      if (m) resolve({ child, port: Number(m[1]) });
    });
    child.on('exit', code => reject(new Error(`mbsc serve exited (${code})`)));
  });
}

// The rows of a run folder's CSV file on the server, parsed by header.
function rows(file) {
  if (!fs.existsSync(file)) return [];
  const [head, ...lines] = fs.readFileSync(file, 'utf8').trim().split('\n');
  const cols = head.split(',');
  return lines.filter(Boolean).map(l => Object.fromEntries(l.split(',').map((v, i) => [cols[i], v])));
}

async function until(what, f, ms = 120000) {
  const end = Date.now() + ms;
  for (;;) {
    const v = await f();
    if (v) return v;
    if (Date.now() > end) throw new Error(`timed out waiting for ${what}`);
    await sleep(200);
  }
}

const progress = page => page.evaluate(() => window.mbscPage && window.mbscPage.started
  ? { ...window.mbscPage.progress(), queued: window.mbscPage.queued, refused: window.mbscPage.refused, done: window.mbscPage.done } : null);

async function shot(page, name) {
  const file = path.join(out, `${name}.png`);
  await page.screenshot({ path: file });
  log(`screenshot ${file}`);
}

// Goes on from the notices on screen with Enter, as a participant does.
async function pastNotices(page) {
  for (let i = 0; i < 20; i++) {
    const p = await progress(page);
    if (!p || p.screen !== 'notice' || p.finished) return;
    await page.keyboard.press('Enter');
    await sleep(400);
  }
}

const { child: server, port } = await startServer();
const base = `http://127.0.0.1:${port}/`;
log(`mbsc serve on ${base}, recording under ${data}`);
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--enable-unsafe-swiftshader', '--use-angle=swiftshader', '--disable-gpu-sandbox',
    '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run',
    '--disable-background-timer-throttling', '--disable-renderer-backgrounding', '--disable-backgrounding-occluded-windows'],
});
let failed = null;
try {
  // 1. W01 by the keys.
  const ctx = await browser.newContext({ viewport: { width: 1280, height: 720 } });
  let page = await ctx.newPage();
  page.on('console', m => { if (m.type() === 'error') log(`page: ${m.text()}`); });
  page.on('pageerror', e => log(`page error: ${e}`));
  const w01 = `${base}?PROLIFIC_PID=W01&study=${STUDY}`;
  await page.goto(w01);
  await until('the first notice', async () => (await progress(page))?.screen === 'notice');
  await sleep(1500);
  await shot(page, 'web-notice-720p');
  await pastNotices(page);
  await until('a training trial in flight', async () => (await progress(page))?.screen === 'playing');
  // The keys fly it: the main engine, then a turn, then let it fall.
  await page.keyboard.down('ArrowUp');
  await sleep(1200);
  await shot(page, 'web-flight-720p');
  await page.keyboard.down('ArrowLeft');
  await sleep(600);
  await page.keyboard.up('ArrowLeft');
  await page.keyboard.up('ArrowUp');
  await until('the key-flown trial to end', async () => (await progress(page))?.trials >= 1, 180000);
  const intro = path.join(data, 'sessions', 'W01', 'intro');
  const first = await until('its row on the server', () => rows(path.join(intro, 'trials.csv'))[0], 30000);
  const steps = rows(path.join(intro, 'steps.csv')).filter(r => r.trial === first.trial);
  if (Number(first.ticks) !== steps.length || steps.length < 10) throw new Error(`trial 0: ${first.ticks} ticks in its row, ${steps.length} steps`);
  if (first.phase !== 'training' || first.pilot !== 'W01' || !first.input_device.includes('keyboard')) {
    throw new Error(`trial 0's row: ${JSON.stringify(first)}`);
  }
  const pressed = steps.filter(s => Number(s.u1) > 0).length;
  if (pressed === 0) throw new Error('no tick of trial 0 has the main engine the keys fired');
  log(`W01 trial 0: ${first.outcome} after ${first.ticks} ticks, ${pressed} with the main engine; row and steps on the server`);
  // 2. Closed mid-trial.
  // In flight: its start is on the server (it leaves as the trial starts; the ticks follow
  // each second). Left alone, the lander comes down within two seconds: closed at once.
  await until('the next trial in flight', async () => {
    await pastNotices(page);
    return rows(path.join(intro, 'started.csv')).some(r => r.trial === '1');
  }, 120000);
  await page.close({ runBeforeUnload: true });
  const aborted = await until('the aborted row', () => rows(path.join(intro, 'trials.csv'))[1], 30000);
  const abortedSteps = rows(path.join(intro, 'steps.csv')).filter(r => r.trial === aborted.trial).length;
  if (aborted.outcome !== 'aborted' || aborted.aborted_by !== 'exit' || Number(aborted.ticks) !== abortedSteps) {
    throw new Error(`the closed page's trial: ${JSON.stringify(aborted)} with ${abortedSteps} steps`);
  }
  log(`W01 trial 1: aborted (the program ended) after ${aborted.ticks} ticks, all on the server`);
  // 3. Reloaded: the resume offer.
  page = await ctx.newPage();
  await page.goto(w01);
  const offer = await until('the resume offer', async () => {
    const p = await progress(page);
    return p?.screen === 'menu' && p.error && p.error.includes('was interrupted') ? p.error : null;
  });
  await sleep(1000);
  await shot(page, 'web-resume-720p');
  log(`W01 reloaded: "${offer}"`);
  await page.keyboard.press('Enter');
  await until('the restarted introduction', async () => (await progress(page))?.screen === 'notice');
  await until('the part set aside on the server', () => fs.existsSync(path.join(data, 'sessions/W01/intro-interrupted-1/intro/trials.csv')), 30000);
  log('W01 restarted: the interrupted introduction moved aside on the server');
  await page.close({ runBeforeUnload: true });
  // 4. W02, the scripted pilot, the whole protocol.
  const ctx2 = await browser.newContext({ viewport: { width: 1920, height: 1080 } });
  const page2 = await ctx2.newPage();
  page2.on('pageerror', e => log(`page error: ${e}`));
  await page2.goto(`${base}?PROLIFIC_PID=W02&study=${STUDY}&pilot=expert`);
  await until('W02 started', async () => (await progress(page2))?.screen === 'notice');
  await shot(page2, 'web-notice-1080p');
  let shotFlight = false, lastPhase = null;
  await until('the end of W02\'s protocol', async () => {
    await pastNotices(page2);
    const p = await progress(page2);
    if (p?.refused) throw new Error(`refused: ${p.refused}`);
    if (p?.phase !== lastPhase) { lastPhase = p?.phase; log(`W02: ${lastPhase}, ${p?.trials} trials`); }
    if (!shotFlight && p?.screen === 'playing' && p.phase && p.phase.startsWith('block')) {
      await sleep(1500);
      if ((await progress(page2))?.screen === 'playing') {
        await shot(page2, 'web-flight-1080p');
        shotFlight = true;
      }
    }
    return p?.done;
  }, 900000);
  await page2.waitForSelector('#complete', { timeout: 30000 });
  await sleep(1000);
  await shot(page2, 'web-end-1080p');
  const href = await page2.getAttribute('#complete', 'href');
  if (href !== 'https://example.org/complete?cc=E2E') throw new Error(`completion link ${href}`);
  // What arrived reads as the native game's recording.
  const report = path.join(tmp, 'report');
  execFileSync(mbsc, ['report', '--in', path.join(data, 'sessions'), '--out', report, '--allow-incomplete'], { stdio: 'inherit' });
  const stats = JSON.parse(fs.readFileSync(path.join(report, 'stats.json'), 'utf8'));
  if (stats.participants !== 1) throw new Error(`the report read ${stats.participants} participants`);
  log(`W02 finished; mbsc report read ${stats.participants} whole participant (W02)`);
  await shot(page2, 'web-end-1080p');
  // 4b. The same flights natively: the same pilot, ID, seed (the default) and scene.
  const variant = fs.existsSync(path.join(data, 'sessions/W02/linear')) ? 'linear' : 'nonlinear';
  const native = path.join(tmp, 'native');
  execFileSync(mbsc, ['rehearse', '--participant', 'W02', '--pilot', 'expert', '--scene', sceneFile,
    '--variant', variant, '--out', native], { stdio: 'inherit' });
  const cmp = compareRecordings(path.join(data, 'sessions', 'W02'), path.join(native, 'W02'));
  fs.writeFileSync(path.join(out, 'native-vs-browser.json'), JSON.stringify(cmp, null, 1));
  for (const l of summary(cmp)) log(`native vs browser: ${l}`);
  for (const [f, r] of Object.entries(cmp.files)) {
    if (r.rows && !r.sameColumns) throw new Error(`${f}: the browser's columns are not the native game's`);
  }
  if (!cmp.files['intro/trials.csv'] || !cmp.files[`${variant}/trials.csv`]) throw new Error(`the native and browser recordings do not hold the same runs: ${JSON.stringify(Object.keys(cmp.files))}`);
  await ctx2.close();
  // 5. W03 by a gamepad: the browser's Gamepad API answered by a pad the test holds.
  const ctx3 = await browser.newContext({ viewport: { width: 1280, height: 720 } });
  await ctx3.addInitScript(() => {
    const button = () => ({ pressed: false, touched: false, value: 0 });
    const pad = { id: 'e2e pad (STANDARD GAMEPAD Vendor: 045e Product: 028e)', index: 0, connected: true,
      mapping: 'standard', timestamp: 0, buttons: Array.from({ length: 17 }, button), axes: [0, 0, 0, 0], vibrationActuator: null };
    window.e2ePad = pad;
    navigator.getGamepads = () => [pad, null, null, null];
  });
  const page3 = await ctx3.newPage();
  page3.on('pageerror', e => log(`page error: ${e}`));
  const padButton = (i, down) => page3.evaluate(([i, down]) => {
    window.e2ePad.buttons[i] = { pressed: down, touched: down, value: down ? 1 : 0 };
    window.e2ePad.timestamp++;
  }, [i, down]);
  const padAxes = axes => page3.evaluate(axes => { window.e2ePad.axes = axes; window.e2ePad.timestamp++; }, axes);
  await page3.goto(`${base}?PROLIFIC_PID=W03&study=${STUDY}`);
  await until('W03 started', async () => (await progress(page3))?.screen === 'notice');
  await sleep(1000);
  for (let i = 0; i < 20; i++) {
    const p = await progress(page3);
    if (p?.screen !== 'notice') break;
    await padButton(0, true); await sleep(300); await padButton(0, false); await sleep(400);
  }
  await until('W03\'s trial in flight (the pad passed the notices)', async () => (await progress(page3))?.screen === 'playing', 30000);
  // The right stick up (the browser's axes: up is -1) fires the main engine, the left stick
  // to one side the side engines; then the main engine alone.
  await padAxes([-1, 0, 0, -1]);
  await sleep(700);
  await padAxes([0, 0, 0, -1]);
  await sleep(500);
  await shot(page3, 'web-gamepad-720p');
  await padAxes([0, 0, 0, 0]);
  await until('the pad-flown trial to end', async () => (await progress(page3))?.trials >= 1, 180000);
  const intro3 = path.join(data, 'sessions', 'W03', 'intro');
  const row3 = await until('W03\'s row on the server', () => rows(path.join(intro3, 'trials.csv'))[0], 30000);
  const steps3 = rows(path.join(intro3, 'steps.csv')).filter(r => r.trial === row3.trial);
  const main3 = steps3.filter(s => Number(s.u1) > 0).length, side3 = steps3.filter(s => Number(s.u2) !== 0).length;
  if (!row3.input_device.includes('gamepad') || main3 === 0 || side3 === 0 || Number(row3.ticks) !== steps3.length) {
    throw new Error(`W03's pad-flown trial: ${JSON.stringify(row3)}, ${main3} ticks with the main engine, ${side3} with a side engine`);
  }
  log(`W03 trial 0 by the pad: ${row3.outcome} after ${row3.ticks} ticks, ${main3} with the main engine, ${side3} with a side engine (input ${row3.input_device})`);
  console.log(`e2e: ok (${((Date.now() - t0) / 1000).toFixed(0)} s; data in ${data})`);
} catch (e) {
  failed = e;
  console.log(`e2e: FAILED: ${e.message}`);
} finally {
  await browser.close();
  server.kill();
}
process.exit(failed ? 1 : 0);
