// A recruitment platform's rush, without a browser: N pages (default 200) arrive within a few
// seconds and each uploads at a page's real rate (a second of ticks each second of flight, a
// trial's start and row between trials), for --seconds (default 300), against one
// `mbsc serve` on loopback that is killed (SIGKILL) at --kill-at seconds (default 90) and started
// again on its port. The flights are a real recording: `mbsc rehearse`'s introduction, each
// page sending its trials under its own ID.
//   node web/e2e/load.mjs --mbsc target/release/mbsc [--pages 200] [--seconds 300] [--kill-at 90]
// Then it checks that every acknowledged upload is on disk, once, and that every trial whose row
// was acknowledged has all its ticks; and it prints the acknowledgments' latency (median, 99th
// percentile, largest) and the server's memory. A benchmark, not a test: it is not in CI.
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import { arg, sleep, startServer as serve } from './serve.mjs';
import os from 'node:os';
import path from 'node:path';

const mbsc = arg('mbsc', 'target/release/mbsc');
const pages = Number(arg('pages', '200'));
const seconds = Number(arg('seconds', '300'));
const killAt = Number(arg('kill-at', '90'));
const root = path.resolve(path.dirname(new URL(import.meta.url).pathname), '..', '..');
const STUDY = 'load-study-key-0123456789';
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'mbsc-load-'));
const data = path.join(tmp, 'data');
const studyFile = path.join(tmp, 'study.ron');
const scene = path.join(root, 'scenes/online-test.ron');
fs.writeFileSync(studyFile, `(study_key: "${STUDY}", experimenter_key: "load-experimenter-key-0123",
  max_participants: ${pages + 10}, scene: Some("${scene}"), test_options: true)`);
const t0 = Date.now();
const now = () => (Date.now() - t0) / 1000;
const log = (...a) => console.log(`load [${now().toFixed(0)} s]`, ...a);

// The flights: a rehearsed introduction's trials (started row, tick lines, trial row).
const native = path.join(tmp, 'native');
execFileSync(mbsc, ['rehearse', '--participant', 'L0', '--pilot', 'expert', '--scene', scene, '--out', native], { stdio: 'ignore' });
const read = f => fs.readFileSync(path.join(native, 'L0', 'intro', f), 'utf8').split('\n').filter(Boolean).slice(1);
const started = read('started.csv'), steps = read('steps.csv'), trials = read('trials.csv');
const flights = trials.map((row, i) => {
  const n = row.split(',')[0];
  return { started: started[i] + '\n', row: row + '\n', ticks: steps.filter(l => l.split(',')[0] === n).map(l => l + '\n') };
});
log(`${flights.length} rehearsed trials of ${flights.map(f => f.ticks.length).join(', ')} ticks; ${pages} pages for ${seconds} s, the server killed at ${killAt} s`);
// One trial's lines renumbered as trial `t` (the first column of each row is the trial).
const as = (line, t) => line.replace(/^\d+/, String(t));

let server = null;
const startServer = port => serve({ mbsc, study: studyFile, data, page: path.join(tmp, 'no-page'), port, stderr: 'ignore' });
const memory = pid => {
  try {
    const s = fs.readFileSync(`/proc/${pid}/status`, 'utf8');
    return { rss: Number(s.match(/VmRSS:\s+(\d+)/)[1]), peak: Number(s.match(/VmHWM:\s+(\d+)/)[1]) };
  } catch { return null; }
};

server = await startServer(0);
const port = server.port;
const base = `http://127.0.0.1:${port}`;
const latencies = [];
let retries = 0, refusedUploads = 0;
const peaks = [];

// Sends `items` until acknowledged (as the page does: the server away, again in a second).
async function send(id, token, items) {
  for (;;) {
    const t = Date.now();
    try {
      const res = await fetch(`${base}/api/upload?study=${STUDY}&participant=${id}&token=${token}`, {
        method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(items) });
      if (res.ok) { latencies.push(Date.now() - t); return; }
      if (res.status < 500) { refusedUploads++; throw new Error(`${id}: refused ${res.status}: ${await res.text()}`); }
    } catch (e) {
      if (String(e).includes('refused')) throw e;
    }
    retries++;
    await sleep(1000);
  }
}

const device = { user_agent: 'load', screen_width: 1920, screen_height: 1080, window_width: 1280, window_height: 720,
  pixel_ratio: 1, fps: 60, webgl_renderer: 'none', webgl2: true, touch_only: false, input: 'keyboard' };

// One page: its start, then its trials at 50 ticks a second, until the time is up.
async function page(k) {
  const id = `L${String(k).padStart(3, '0')}`;
  await sleep(k * 15);
  let token;
  for (;;) {
    try {
      const r = await fetch(`${base}/api/start?study=${STUDY}&participant=${id}`, { method: 'POST',
        headers: { 'content-type': 'application/json' }, body: JSON.stringify({ device }) });
      if (r.ok) { token = (await r.json()).token; break; }
      throw new Error(`${id}: start refused ${r.status}`);
    } catch (e) {
      if (String(e).includes('refused')) throw e;
      await sleep(1000);
    }
  }
  const acked = { trials: 0, ticks: 0 };
  await send(id, token, [{ kind: 'open', run: 'intro' }]);
  for (let t = 0; now() < seconds; t++) {
    const f = flights[t % flights.length];
    await send(id, token, [{ kind: 'started', run: 'intro', trial: t, row: as(f.started, t) }]);
    for (let from = 0; from < f.ticks.length; from += 50) {
      const lines = f.ticks.slice(from, from + 50).map(l => as(l, t)).join('');
      const due = Date.now() + 1000;
      await send(id, token, [{ kind: 'steps', run: 'intro', trial: t, from, lines }]);
      acked.ticks += Math.min(50, f.ticks.length - from);
      await sleep(Math.max(0, due - Date.now()));
    }
    await send(id, token, [{ kind: 'trial', run: 'intro', trial: t, row: as(f.row, t) }]);
    acked.trials++;
  }
  return { id, ...acked };
}

let killed = false;
const watch = setInterval(async () => {
  const m = memory(server.child.pid);
  if (m) peaks.push(m);
  if (!killed && now() >= killAt) {
    killed = true;
    server.child.kill('SIGKILL');
    log(`the server killed (SIGKILL), ${latencies.length} uploads acknowledged so far`);
    await sleep(500);
    server = await startServer(port);
    log('the server started again');
  }
}, 1000);
let failed = null;
try {
  const done = await Promise.all(Array.from({ length: pages }, (_, k) => page(k)));
  clearInterval(watch);
  // Every acknowledged trial and tick is on disk, once; every acknowledged trial whole.
  let trialsOnDisk = 0, ticksOnDisk = 0;
  for (const d of done) {
    const dir = path.join(data, 'sessions', d.id, 'intro');
    const rows = fs.readFileSync(path.join(dir, 'trials.csv'), 'utf8').trim().split('\n').slice(1);
    const ticks = fs.readFileSync(path.join(dir, 'steps.csv'), 'utf8').trim().split('\n').slice(1);
    const numbers = rows.map(r => Number(r.split(',')[0]));
    if (numbers.some((n, i) => n !== i)) throw new Error(`${d.id}: trials ${numbers}`);
    if (rows.length < d.trials) throw new Error(`${d.id}: ${d.trials} trials acknowledged, ${rows.length} on disk`);
    if (ticks.length < d.ticks) throw new Error(`${d.id}: ${d.ticks} ticks acknowledged, ${ticks.length} on disk`);
    for (const r of rows) {
      const n = r.split(',')[0];
      const want = flights[Number(n) % flights.length].ticks.length;
      const have = ticks.filter(l => l.split(',')[0] === n).length;
      if (have !== want) throw new Error(`${d.id}: trial ${n} has ${have} ticks on disk, its row ${want}`);
    }
    trialsOnDisk += rows.length; ticksOnDisk += ticks.length;
  }
  latencies.sort((a, b) => a - b);
  const at = p => latencies[Math.min(latencies.length - 1, Math.floor(p * latencies.length))];
  const peak = Math.max(...peaks.map(p => p.peak)), rss = Math.max(...peaks.map(p => p.rss));
  console.log(`load: ok: ${pages} pages for ${seconds} s, the server killed at ${killAt} s and started again; ` +
    `${latencies.length} uploads acknowledged (${retries} retries), all on disk once: ${trialsOnDisk} trials, ${ticksOnDisk} ticks; ` +
    `acknowledgment latency median ${at(0.5)} ms, 99th percentile ${at(0.99)} ms, largest ${latencies[latencies.length - 1]} ms; ` +
    `the server's memory at most ${(rss / 1024).toFixed(0)} MB resident (peak ${(peak / 1024).toFixed(0)} MB)`);
} catch (e) {
  failed = e;
  console.log(`load: FAILED: ${e.message}`);
} finally {
  clearInterval(watch);
  server.child.kill();
  if (!failed) fs.rmSync(tmp, { recursive: true, force: true });
}
process.exit(failed ? 1 : 0);
