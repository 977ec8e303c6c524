// What the browser tests, the frame-time benchmark and the load client share: their command
// line, `mbsc serve` started on a port of loopback (0: a free one), resolved with its port once
// it listens, headless Chromium's launch, and what a test asks of a page.
import { spawn } from 'node:child_process';
import readline from 'node:readline';

// `--name VALUE` from the command line, or `def`.
export const arg = (name, def) => {
  const i = process.argv.indexOf(`--${name}`);
  return i > 0 ? process.argv[i + 1] : def;
};

// `mbsc serve` with the study file, data folder and page folder; `stderr` is 'inherit',
// 'ignore', or a function given each chunk of the server's standard error.
export function startServer({ mbsc, study, data, page, port = 0, stderr = 'inherit' }) {
  return new Promise((resolve, reject) => {
    const child = spawn(mbsc, ['serve', '--study', study, '--data', data, '--page', page,
      '--listen', `127.0.0.1:${port}`], { stdio: ['ignore', 'pipe', typeof stderr === 'function' ? 'pipe' : stderr] });
    if (typeof stderr === 'function') child.stderr.on('data', stderr);
    readline.createInterface({ input: child.stdout }).on('line', l => {
      const m = l.match(/http:\/\/127\.0\.0\.1:(\d+)/);
      if (m) resolve({ child, port: Number(m[1]) });
    });
    child.on('exit', code => reject(new Error(`mbsc serve exited (${code})`)));
  });
}

export const sleep = ms => new Promise(r => setTimeout(r, ms));

// Polls `f` every 200 ms until it gives something, or throws after `ms`.
export async function until(what, f, ms = 120000) {
  const end = Date.now() + ms;
  for (;;) {
    const v = await f();
    if (v) return v;
    if (Date.now() > end) throw new Error(`timed out waiting for ${what}`);
    await sleep(200);
  }
}

// Headless Chromium as these machines run it: software WebGL (SwiftShader), and nothing
// throttled in the background (several pages fly at once).
export const launchChromium = chromium => chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--enable-unsafe-swiftshader', '--use-angle=swiftshader', '--disable-gpu-sandbox',
    '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run',
    '--disable-background-timer-throttling', '--disable-renderer-backgrounding', '--disable-backgrounding-occluded-windows'],
});

// The game's progress on a page (`window.mbscPage`), once it started.
export const progress = page => page.evaluate(() => window.mbscPage && window.mbscPage.started
  ? { ...window.mbscPage.progress(), queued: window.mbscPage.queued, refused: window.mbscPage.refused, done: window.mbscPage.done } : null);

// The page's step: check, consent, fullscreen, loading, game, or an ending.
export const step = page => page.evaluate(() => window.mbscPage && window.mbscPage.step);

// The page's frame time: the intervals between animation frames over `ms`.
export const frameTimes = (page, ms) => page.evaluate(ms => new Promise(resolve => {
  const d = []; let last = null; const end = performance.now() + ms;
  const f = t => { if (last !== null) d.push(t - last); last = t; if (t < end) requestAnimationFrame(f); else {
    d.sort((a, b) => a - b); resolve({ frames: d.length, median_ms: d[d.length >> 1], mean_ms: d.reduce((a, b) => a + b, 0) / d.length, p95_ms: d[Math.floor(d.length * 0.95)] }); } };
  requestAnimationFrame(f);
}), ms);
