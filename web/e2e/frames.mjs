// The page's frame time in flight, for builds of the page set side by side in one run
// (docs/online.md, "Measured"): a benchmark, not a test.
//   node web/e2e/frames.mjs --mbsc target/release/mbsc --pages web/dist,/tmp/dist-O2 [--rounds 3] [--seconds 5] [--viewport 1920x1080]
// Each round, each build in turn: `mbsc serve` on it (the short test protocol, the test pilot
// `expert`), a page of `--viewport` through the way in to the first block's flight under SAC, then the
// intervals between animation frames for `--seconds`. It prints each measurement, then per build
// the median of its rounds' medians and its ratio to the first build's, and the module's bytes
// (raw, gzip, brotli). Builds alternate, so a machine's drift falls on all of them alike. Under
// SwiftShader the browser's software rendering takes most of a 1080p frame; a small viewport
// leaves more of it to the module.
import { chromium } from 'playwright-core';
import { arg, frameTimes, launchChromium, progress, sleep, startServer, step, until } from './serve.mjs';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

const mbsc = arg('mbsc', 'target/release/mbsc');
const pages = arg('pages', 'web/dist').split(',');
const rounds = Number(arg('rounds', '3'));
const seconds = Number(arg('seconds', '5'));
const [width, height] = arg('viewport', '1920x1080').split('x').map(Number);
const root = path.resolve(path.dirname(new URL(import.meta.url).pathname), '..', '..');
const STUDY = 'frames-study-key-0123456789';
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'mbsc-frames-'));
const studyFile = path.join(tmp, 'study.ron');
fs.writeFileSync(studyFile, `(
  study_key: "${STUDY}",
  experimenter_key: "frames-experimenter-key-0123456789",
  max_participants: 1000,
  device: (min_width: 320, min_height: 200, min_fps: 1.0),
  scene: Some("${path.join(root, 'scenes/online-test.ron')}"),
  test_options: true,
)`);
for (const p of pages) {
  if (!fs.existsSync(path.join(p, 'mbsc_bg.wasm'))) throw new Error(`${p} holds no page (web/build it)`);
}
const size = p => ['mbsc_bg.wasm', 'mbsc_bg.wasm.gz', 'mbsc_bg.wasm.br'].map(f => fs.statSync(path.join(p, f)).size);
const median = xs => [...xs].sort((a, b) => a - b)[xs.length >> 1];

const browser = await launchChromium(chromium);
const results = pages.map(() => []);
let n = 0;
try {
  for (let r = 0; r < rounds; r++) {
    for (const [i, page] of pages.entries()) {
      const { child, port } = await startServer({ mbsc, study: studyFile, data: path.join(tmp, `data-${n}`), page, stderr: 'ignore' });
      const ctx = await browser.newContext({ viewport: { width, height } });
      try {
        const p = await ctx.newPage();
        const t0 = Date.now();
        await p.goto(`http://127.0.0.1:${port}/?PROLIFIC_PID=F${n++}&study=${STUDY}&pilot=expert`);
        await until('full screen asked', async () => (await step(p)) === 'fullscreen', 60000);
        await p.click('#go');
        await until('the game', async () => (await progress(p)) !== null, 120000);
        const loaded = (Date.now() - t0) / 1000;
        await until('the first block in flight', async () => {
          const s = await progress(p);
          if (s?.screen === 'notice') await p.keyboard.press('Enter');
          return s?.screen === 'playing' && s.phase?.startsWith('block');
        }, 600000);
        await sleep(1000);
        const ft = await frameTimes(p, seconds * 1000);
        results[i].push(ft.median_ms);
        console.log(`frames: round ${r + 1}, ${page}: median ${ft.median_ms.toFixed(1)} ms, mean ${ft.mean_ms.toFixed(1)} ms, 95th percentile ${ft.p95_ms.toFixed(1)} ms over ${ft.frames} frames; loaded and started in ${loaded.toFixed(1)} s`);
      } finally {
        await ctx.close();
        child.kill();
      }
    }
  }
} finally {
  await browser.close();
}
const base = median(results[0]);
for (const [i, page] of pages.entries()) {
  const [raw, gz, br] = size(page);
  const m = median(results[i]);
  console.log(`frames: ${page} at ${width}x${height}: median frame ${m.toFixed(1)} ms (x${(m / base).toFixed(2)} of the first) over ${rounds} rounds; module ${raw} bytes, ${gz} gzip, ${br} brotli`);
}
