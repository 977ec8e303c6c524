// The participant's page, end to end, in headless Chromium against `mbsc serve`
// (docs/online.md):
//   node web/e2e/run.mjs --mbsc target/release/mbsc --page web/dist --out DIR
// It starts the server on a free port with the short test protocol (scenes/online-test.ron), a
// consent text, three places and a link per ending, then, in the browser:
//   1. W01 (1280x720, the keyboard): the device check, the consent, full screen asked, the
//      notices passed with Enter, a training trial flown by key presses, its rows in the native
//      format on the server; the page hidden mid-trial pauses it;
//   2. closes the page mid-trial and checks the `aborted` row (the program ended);
//   3. reloads: no menu, no offer; a notice, then the introduction goes on at its next trial
//      (2) in the same folder on the server;
//   4. W02 (1920x1080, the test option `pilot=expert`): the whole protocol, to the end screen
//      and the completion link; then `mbsc rehearse` flies W02's protocol natively with the same
//      pilot, seed and scene, and compare.mjs sets the two side by side, number by number;
//   5. D01 does not agree (the NO_CONSENT link, nothing recorded but the answer); a phone and
//      a small window are refused by the device check (the INCOMPATIBLE_DEVICE link);
//   6. W03 (1280x720, a gamepad through the browser's Gamepad API): passes the notices with
//      the pad's A button and flies a training trial with its stick;
//   7. W04 finds the study full (its link);
// and takes screenshots of each screen (DIR/*.png). It ends on one line: `e2e: ok ...` or the
// failure.
import { chromium } from 'playwright-core';
import { arg, frameTimes, launchChromium, progress, sleep, startServer as serve, step, until } from './serve.mjs';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { compareRecordings, summary } from './compare.mjs';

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
const consentFile = path.join(tmp, 'consent.md');
fs.writeFileSync(consentFile, `# About this study

You will fly a simulated lunar lander with the keyboard or a gamepad, for about 30 minutes.
In some parts a computer helps you with the engines.

## Your data

- We record your flights and the time you took, under your Prolific ID.
- We record what browser and screen you use.
- You may stop at any time by closing the page.

If you agree to take part, choose **I agree**.
`);
fs.writeFileSync(studyFile, `(
  study_key: "${STUDY}",
  experimenter_key: "${EXPERIMENTER}",
  max_participants: 3,
  consent: Some("consent.md"),
  // Software rendering on a busy 2-core machine draws 1080p at well under 30 frames a second:
  // the check's frame rate is held to 5 here (tests/it/arrivals.rs refuses a slow browser).
  device: (min_fps: 5.0),
  links: (
    completed: Some("https://example.org/complete?cc=E2E"),
    no_consent: Some("https://example.org/complete?cc=NOCONSENT"),
    incompatible_device: Some("https://example.org/complete?cc=DEVICE"),
    study_full: Some("https://example.org/complete?cc=FULL"),
  ),
  scene: Some("${sceneFile}"),
  test_options: true,
)`);

const t0 = Date.now();
const log = (...a) => console.log(`e2e [${((Date.now() - t0) / 1000).toFixed(1)} s]`, ...a);

const startServer = () => serve({ mbsc, study: studyFile, data, page: pageDir,
  stderr: d => process.stderr.write(`server: ${d}`) });

// The rows of a run folder's CSV file on the server, parsed by header.
function rows(file) {
  if (!fs.existsSync(file)) return [];
  const [head, ...lines] = fs.readFileSync(file, 'utf8').trim().split('\n');
  const cols = head.split(',');
  return lines.filter(Boolean).map(l => Object.fromEntries(l.split(',').map((v, i) => [cols[i], v])));
}

async function shot(page, name) {
  const file = path.join(out, `${name}.png`);
  await page.screenshot({ path: file });
  log(`screenshot ${file}`);
}

// A new participant's way in: the device check, the information sheet (agreed), full screen's
// click; screenshots of each screen, named `name-SCREEN`.
async function wayIn(page, name) {
  await until('the device check', async () => ['check', 'consent'].includes(await step(page)), 30000);
  if ((await step(page)) === 'check') await shot(page, `${name}-check`);
  await until('the information sheet', async () => (await step(page)) === 'consent', 30000);
  await sleep(300);
  await shot(page, `${name}-consent`);
  await page.click('#agree');
  await until('full screen asked', async () => (await step(page)) === 'fullscreen', 30000);
  await shot(page, `${name}-fullscreen`);
  await page.click('#go');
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

// Step 8's study: its own server, keys and folder, room for twenty.
async function arrivals() {
  const key = 'e2e-arrivals-key-0123456789', exp = 'e2e-arrivals-experimenter-0123456789';
  const dir = path.join(tmp, 'arrivals');
  fs.mkdirSync(dir);
  const file = path.join(dir, 'study.ron');
  fs.writeFileSync(file, fs.readFileSync(studyFile, 'utf8').replace(STUDY, key).replace(EXPERIMENTER, exp)
    .replace('max_participants: 3', 'max_participants: 20').replace('consent: Some("consent.md")', `consent: Some("${consentFile}")`));
  const { child, port: p } = await serve({ mbsc, study: file, data: path.join(dir, 'data'), page: pageDir,
    stderr: d => process.stderr.write(`arrivals server: ${d}`) });
  const at = `http://127.0.0.1:${p}/`;
  const rowOf = id => {
    const m = fs.readFileSync(path.join(dir, 'data/server/participants', `${id}.ron`), 'utf8').match(/row:Some\((\d+)\)/);
    return m ? Number(m[1]) : null;
  };
  // A participant's way in as far as the server's start (the row is given there), then gone.
  const arrive = async (id, agree = true) => {
    const c = await browser.newContext({ viewport: { width: 1280, height: 720 } });
    const pg = await c.newPage();
    await pg.goto(`${at}?PROLIFIC_PID=${id}&study=${key}`);
    await until(`${id}'s information sheet`, async () => (await step(pg)) === 'consent', 30000);
    await pg.click(agree ? '#agree' : '#decline');
    if (agree) await until(`${id}'s start`, async () => (await step(pg)) === 'fullscreen', 30000);
    else await pg.waitForSelector('#end-link', { timeout: 30000 });
    await c.close();
    return agree ? rowOf(id) : null;
  };
  try {
    const rows = [];
    for (let i = 1; i <= 12; i++) rows.push(await arrive(`R${String(i).padStart(2, '0')}`));
    const count = rs => [0, 1, 2, 3].map(r => rs.filter(x => x === r).length).join('-');
    if (count(rows) !== '3-3-3-3') throw new Error(`twelve arrivals gave rows ${rows.join(',')} (${count(rows)})`);
    log(`twelve arrivals in the browser: rows ${rows.join(',')}, three on each`);
    const c = await browser.newContext({ viewport: { width: 1920, height: 1080 } });
    const status = await c.newPage();
    status.on('dialog', d => d.accept());
    await status.goto(`${at}status?key=${exp}`);
    const cells = async () => (await status.textContent('body')).match(/row \d: \d+/g).join(', ');
    if ((await cells()) !== 'row 0: 3, row 1: 3, row 2: 3, row 3: 3') throw new Error(`the status page's rows: ${await cells()}`);
    await shot(status, 'web-1080p-status-twelve');
    // R06 is marked returned with the page's own button.
    const freed = rowOf('R06');
    await status.click('tr:has(td:text-is("R06")) button');
    await status.waitForURL(/\/status\?key=/);
    const after = await cells();
    if (!after.includes(`row ${freed}: 2`)) throw new Error(`after R06's return: ${after}`);
    if (await arrive('R13', false) !== null || rowOf('R13') !== null) throw new Error('the decline was given a row');
    const r14 = await arrive('R14');
    if (r14 !== freed) throw new Error(`R14 got row ${r14}, not R06's freed row ${freed}`);
    await status.goto(`${at}status?key=${exp}`);
    const text = await status.textContent('body');
    if ((await cells()) !== 'row 0: 3, row 1: 3, row 2: 3, row 3: 3' || !text.includes('1 declined consent') || !text.includes('1 returned')) {
      throw new Error(`the status page at the end: ${await cells()}; ${text.slice(0, 300)}`);
    }
    await shot(status, 'web-1080p-status-returned');
    log(`R06 marked returned on the status page frees row ${freed}; R13 declines (no row); R14 gets row ${freed}`);
    await c.close();
  } finally {
    child.kill();
  }
}

const { child: server, port } = await startServer();
const base = `http://127.0.0.1:${port}/`;
log(`mbsc serve on ${base}, recording under ${data}`);
const browser = await launchChromium(chromium);
let failed = null;
try {
  // 1. W01 by the keys.
  const ctx = await browser.newContext({ viewport: { width: 1280, height: 720 } });
  let page = await ctx.newPage();
  page.on('console', m => { if (m.type() === 'error') log(`page: ${m.text()}`); });
  page.on('pageerror', e => log(`page error: ${e}`));
  const w01 = `${base}?PROLIFIC_PID=W01&study=${STUDY}&STUDY_ID=60f0c2a1b2c3d4e5f6a7b8c9&SESSION_ID=7a1b2c3d4e5f60718293a4b5`;
  await page.goto(w01);
  await wayIn(page, 'web-720p');
  await until('the first notice', async () => (await progress(page))?.screen === 'notice');
  await sleep(1500);
  await shot(page, 'web-720p-notice');
  const w01contact = fs.readFileSync(path.join(data, 'server/participants/W01.ron'), 'utf8');
  for (const want of ['agreed:true', 'row:Some(0)', '60f0c2a1b2c3d4e5f6a7b8c9', '7a1b2c3d4e5f60718293a4b5', 'webgl2:true']) {
    if (!w01contact.includes(want)) throw new Error(`W01's record on the server lacks ${want}: ${w01contact}`);
  }
  await pastNotices(page);
  await until('a training trial in flight', async () => (await progress(page))?.screen === 'playing');
  // Hidden mid-trial (another tab): the trial pauses, and says so on the way back.
  await page.evaluate(() => {
    Object.defineProperty(document, 'visibilityState', { value: 'hidden', configurable: true });
    document.dispatchEvent(new Event('visibilitychange'));
  });
  await until('the trial paused while hidden', async () => (await progress(page))?.screen === 'paused', 10000);
  await sleep(1000);
  await page.evaluate(() => {
    Object.defineProperty(document, 'visibilityState', { value: 'visible', configurable: true });
    document.dispatchEvent(new Event('visibilitychange'));
  });
  await sleep(800);
  await shot(page, 'web-720p-paused-hidden');
  await page.keyboard.press('Enter');
  await until('the trial flying again', async () => (await progress(page))?.screen === 'playing', 10000);
  log('W01: the page hidden mid-trial paused it; Enter resumed it');
  // The keys fly it: the main engine, then a turn, then let it fall.
  await page.keyboard.down('ArrowUp');
  await sleep(1200);
  await shot(page, 'web-720p-flight');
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
  // The page was hidden for a second or more of this trial: its row says how long.
  if (!(Number(first.hidden_seconds) >= 0.8) || first.fullscreen_exits === '') {
    throw new Error(`trial 0's attention columns: hidden ${first.hidden_seconds} s, unfocused ${first.unfocused_seconds} s, full screen left ${first.fullscreen_exits} times`);
  }
  const pressed = steps.filter(s => Number(s.u1) > 0).length;
  if (pressed === 0) throw new Error('no tick of trial 0 has the main engine the keys fired');
  log(`W01 trial 0: ${first.outcome} after ${first.ticks} ticks, ${pressed} with the main engine, hidden ${first.hidden_seconds} s; row and steps on the server`);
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
  // 3. Reloaded: straight on, no menu, no offer, no second consent.
  page = await ctx.newPage();
  await page.goto(w01);
  await until('full screen asked again', async () => (await step(page)) === 'fullscreen', 30000);
  await page.click('#go');
  await until('the notice it goes on after', async () => (await progress(page))?.screen === 'notice');
  let sawMenu = false;
  for (let i = 0; i < 10; i++) { if ((await progress(page))?.screen === 'menu') sawMenu = true; await sleep(100); }
  if (sawMenu) throw new Error('the reloaded page showed the menu');
  await sleep(800);
  await shot(page, 'web-720p-reloaded');
  // Past the notice, the introduction goes on at trial 2, in the same folder: nothing set aside.
  await pastNotices(page);
  await until('trial 2 started in the same introduction', () => rows(path.join(intro, 'started.csv')).some(r => r.trial === '2'), 60000);
  if (fs.readdirSync(path.join(data, 'sessions/W01')).some(n => n.includes('interrupted'))) throw new Error('the reload set the introduction aside');
  log('W01 reloaded: straight on, a notice, then trial 2 in the same introduction');
  await page.close({ runBeforeUnload: true });
  // 4. W02, the scripted pilot, the whole protocol.
  const ctx2 = await browser.newContext({ viewport: { width: 1920, height: 1080 } });
  const page2 = await ctx2.newPage();
  page2.on('pageerror', e => log(`page error: ${e}`));
  await page2.goto(`${base}?PROLIFIC_PID=W02&study=${STUDY}&pilot=expert`);
  await wayIn(page2, 'web-1080p');
  await until('W02 started', async () => (await progress(page2))?.screen === 'notice');
  await sleep(1000);
  await shot(page2, 'web-1080p-notice');
  let shotFlight = false, lastPhase = null;
  await until('the end of W02\'s protocol', async () => {
    await pastNotices(page2);
    const p = await progress(page2);
    if (p?.refused) throw new Error(`refused: ${p.refused}`);
    if (p?.phase !== lastPhase) { lastPhase = p?.phase; log(`W02: ${lastPhase}, ${p?.trials} trials`); }
    if (!shotFlight && p?.screen === 'playing' && p.phase && p.phase.startsWith('block')) {
      await sleep(1500);
      if ((await progress(page2))?.screen === 'playing') {
        await shot(page2, 'web-1080p-flight');
        shotFlight = true;
        const ft = await frameTimes(page2, 3000);
        fs.writeFileSync(path.join(out, 'frame-times.json'), JSON.stringify(ft, null, 1));
        log(`W02's frame time in flight under SAC (1080p): median ${ft.median_ms.toFixed(1)} ms, mean ${ft.mean_ms.toFixed(1)} ms, 95th percentile ${ft.p95_ms.toFixed(1)} ms over ${ft.frames} frames`);
      }
    }
    return p?.done;
  }, 900000);
  await page2.waitForSelector('#complete', { timeout: 30000 });
  await sleep(1000);
  await shot(page2, 'web-1080p-end');
  // The same end in a window of 1280x720.
  await page2.setViewportSize({ width: 1280, height: 720 });
  await sleep(1500);
  await shot(page2, 'web-720p-end');
  await page2.setViewportSize({ width: 1920, height: 1080 });
  const href = await page2.getAttribute('#complete', 'href');
  if (href !== 'https://example.org/complete?cc=E2E') throw new Error(`completion link ${href}`);
  // What arrived reads as the native game's recording.
  const report = path.join(tmp, 'report');
  execFileSync(mbsc, ['report', '--in', path.join(data, 'sessions'), '--out', report, '--allow-incomplete'], { stdio: 'inherit' });
  const stats = JSON.parse(fs.readFileSync(path.join(report, 'stats.json'), 'utf8'));
  if (stats.participants !== 1) throw new Error(`the report read ${stats.participants} participants`);
  log(`W02 finished; mbsc report read ${stats.participants} whole participant (W02)`);
  const record = fs.readFileSync(path.join(data, 'sessions/W02/participant.ron'), 'utf8');
  if (!record.includes('web:') || !record.includes('row: 1') || !record.includes('agreed: true')) {
    throw new Error(`W02's participant.ron lacks the page's record (row 1, the consent): ${record}`);
  }
  // 4b. The same flights natively: the same pilot, ID, seed (the default) and scene.
  const variant = fs.existsSync(path.join(data, 'sessions/W02/linear')) ? 'linear' : 'nonlinear';
  const native = path.join(tmp, 'native');
  // The row the server gave W02 (the native menu's rule would give it row 2).
  const row = fs.readFileSync(path.join(data, 'server/participants/W02.ron'), 'utf8').match(/row:Some\((\d+)\)/)[1];
  execFileSync(mbsc, ['rehearse', '--participant', 'W02', '--pilot', 'expert', '--scene', sceneFile,
    '--variant', variant, '--row', row, '--out', native], { stdio: 'inherit' });
  const cmp = compareRecordings(path.join(data, 'sessions', 'W02'), path.join(native, 'W02'));
  fs.writeFileSync(path.join(out, 'native-vs-browser.json'), JSON.stringify(cmp, null, 1));
  for (const l of summary(cmp)) log(`native vs browser: ${l}`);
  for (const [f, r] of Object.entries(cmp.files)) {
    if (r.rows && !r.sameColumns) throw new Error(`${f}: the browser's columns are not the native game's`);
  }
  if (!cmp.files['intro/trials.csv'] || !cmp.files[`${variant}/trials.csv`]) throw new Error(`the native and browser recordings do not hold the same runs: ${JSON.stringify(Object.keys(cmp.files))}`);
  await ctx2.close();
  // 5. The other endings, each with its link (while places are left: a full study turns a new
  // ID away before its device check).
  const ending = async (ctxOptions, id, name, act) => {
    const c = await browser.newContext(ctxOptions);
    const p = await c.newPage();
    p.on('pageerror', e => log(`page error: ${e}`));
    await p.goto(`${base}?PROLIFIC_PID=${id}&study=${STUDY}`);
    if (act) await act(p);
    await p.waitForSelector('#end-link', { timeout: 30000 });
    await sleep(300);
    await shot(p, name);
    const r = { step: await step(p), href: await p.getAttribute('#end-link', 'href'), text: await p.textContent('#card') };
    await c.close();
    return r;
  };
  const d01 = await ending({ viewport: { width: 1280, height: 720 } }, 'D01', 'web-720p-declined', async p => {
    await until('the information sheet', async () => (await step(p)) === 'consent', 30000);
    await p.click('#decline');
  });
  if (d01.href !== 'https://example.org/complete?cc=NOCONSENT') throw new Error(`the decline's link: ${JSON.stringify(d01)}`);
  const d01contact = fs.readFileSync(path.join(data, 'server/participants/D01.ron'), 'utf8');
  if (!d01contact.includes('Declined') || !d01contact.includes('agreed:false') || fs.existsSync(path.join(data, 'sessions/D01'))) {
    throw new Error(`the decline recorded more than itself: ${d01contact}`);
  }
  log('D01 did not agree: the NO_CONSENT link, and nothing recorded but the answer');
  const phone = await ending({ viewport: { width: 390, height: 844 }, isMobile: true, hasTouch: true, deviceScaleFactor: 3 }, 'P01', 'web-phone-refused');
  if (phone.href !== 'https://example.org/complete?cc=DEVICE' || !phone.text.includes('phone')) throw new Error(`the phone: ${JSON.stringify(phone)}`);
  const small = await ending({ viewport: { width: 800, height: 500 } }, 'P02', 'web-small-window-refused');
  if (small.href !== 'https://example.org/complete?cc=DEVICE' || !small.text.includes('800 x 500')) throw new Error(`the small window: ${JSON.stringify(small)}`);
  log(`P01 (a phone) and P02 (800x500) refused: "${small.text.replace(/\s+/g, ' ').slice(0, 160)}"`);
  // 6. W03 by a gamepad: the browser's Gamepad API answered by a pad the test holds.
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
  await wayIn(page3, 'web-pad-720p');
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
  await ctx3.close();
  // 7. A fourth place: the study is full.
  const full = await ending({ viewport: { width: 1920, height: 1080 } }, 'W04', 'web-1080p-full');
  if (full.href !== 'https://example.org/complete?cc=FULL' || full.step !== 'study-full') throw new Error(`the full study: ${JSON.stringify(full)}`);
  log('W04 found the study full (three places): its link');
  // 8. Arrivals, in a study of its own: twelve participants one after another through the
  // check and the consent get three on each of the four rows; one is marked returned on the
  // status page, the next declines and holds no row, and the one after gets the freed row.
  await arrivals();
  console.log(`e2e: ok (${((Date.now() - t0) / 1000).toFixed(0)} s; data in ${data})`);
} catch (e) {
  failed = e;
  console.log(`e2e: FAILED: ${e.message}`);
} finally {
  await browser.close();
  server.kill();
}
process.exit(failed ? 1 : 0);
