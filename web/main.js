// The participant's page (docs/online.md). In order: the study server says how this visit
// goes on (`/api/study`: a new participant, one who started before, or a refusal such as a
// full study); a new participant's browser is checked against the study's limits (WebGL2, the
// window's size, a keyboard or gamepad, the frame rate), then the information sheet is shown
// with "I agree" and "I do not agree"; the server starts the protocol (`/api/start`: the
// consent, the device, the platform's IDs; it assigns the Latin-square row); the page asks for
// full screen with a click; the game (the wasm module, src/view/web.rs) runs the protocol.
// The module streams in with a progress bar from the moment the device check passes.
//
// What the game records arrives here as items (src/bookkeeping/outbox.rs), which go to the
// server in order, each until it is acknowledged. Unsent items are kept in the browser's
// storage, so a reload sends them first; the server takes a repeat as a repeat. At the end the
// server gives the completion link once it holds the whole session (`/api/finish`).
import init, { start, take_uploads, abort_in_flight, progress, page_hidden, attention } from './mbsc.js';

const q = new URLSearchParams(location.search);
const participant = q.get('PROLIFIC_PID') || q.get('participant') || '';
const study = q.get('study') || '';
const variant = q.get('variant') || '';
const pilot = q.get('pilot');
const seed = q.get('seed');
const platform = { study_id: q.get('STUDY_ID'), session_id: q.get('SESSION_ID') };
const word = document.getElementById('word');
const canvas = document.getElementById('mbsc');
const cover = document.getElementById('screen');
const card = document.getElementById('card');

// The longest body of one upload (the server reads up to 1 MiB) and of one beacon.
const MAX_BATCH = 512 * 1024;
const MAX_BEACON = 60 * 1024;

const place = `mbsc:${location.pathname}:${study.slice(0, 8)}:${participant}`;
let token = localStorage.getItem(`${place}:token`) || '';
let queue = JSON.parse(localStorage.getItem(`${place}:queue`) || '[]');
let sending = false;
let refused = null;
let answer = null;
let acknowledged = 0;
let completion = null;

// What the browser test reads (web/e2e/run.mjs).
const state = { participant, step: 'loading', device: null, link: null, loaded: 0, total: 0,
                get queued() { return queue.length; }, get acknowledged() { return acknowledged; },
                get refused() { return refused; }, progress: () => JSON.parse(progress()), started: false, done: false };
window.mbscPage = state;

const esc = s => String(s).replace(/[&<>"']/g, c => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' }[c]));

// The card's content (the progress bar stays below it).
function show(step, html) {
  state.step = step;
  const bar = document.getElementById('bar');
  card.innerHTML = html;
  card.appendChild(bar);
  cover.hidden = false;
}

// The end of a visit: why, and the platform's link for it (or a word to return to it).
function end(step, title, why, link) {
  state.link = link || null;
  document.getElementById('bar').hidden = true;
  const go = link ? `<p><a id="end-link" href="${esc(link)}">Return to the study's website</a></p>`
                  : '<p class="dim">You can close this page.</p>';
  show(step, `<h1>${esc(title)}</h1>${why}${go}`);
}

function say(html) {
  word.innerHTML = html;
  word.style.display = html ? 'block' : 'none';
}

function keep() {
  localStorage.setItem(`${place}:queue`, JSON.stringify(queue));
}

function url(path, extra) {
  return `${path}?` + new URLSearchParams({ study, participant, ...extra });
}

async function api(method, path, extra, body) {
  const res = await fetch(url(path, extra), body === undefined ? { method } : {
    method, headers: { 'content-type': 'application/json' }, body: JSON.stringify(body),
  });
  const json = await res.json().catch(() => ({}));
  return { ok: res.ok, status: res.status, json };
}

// A refusal that ends the visit (a full study, a decline, a refused device) has its link.
function refusedVisit(r) {
  const words = {
    'study-full': ['The study is full', '<p>All the places in this study are taken. Thank you for your interest.</p>'],
    'no-consent': ['You chose not to take part', '<p>You did not agree to take part, so nothing more is recorded. Thank you for considering the study.</p>'],
    'incompatible-device': ['This device cannot run the study', `<ul class="why">${(r.json.error || '').split('; ').map(w => `<li>${esc(w)}</li>`).join('')}</ul>`],
  };
  if (r.json.ending && words[r.json.ending]) {
    const [title, why] = words[r.json.ending];
    end(r.json.ending, title, why, r.json.link);
  } else {
    end('refused', 'The study cannot start', `<p>${esc(r.json.error || r.status)}.</p><p>Please tell the experimenter.</p>`, null);
  }
}

// --- The device check -----------------------------------------------------------------------

function frameRate(seconds) {
  return new Promise(resolve => {
    let frames = 0, first = null;
    const step = t => {
      if (first === null) first = t;
      else frames += 1;
      if (t - first >= seconds * 1000) resolve(frames / ((t - first) / 1000));
      else requestAnimationFrame(step);
    };
    requestAnimationFrame(step);
  });
}

async function measureDevice(limits) {
  const gl = document.createElement('canvas').getContext('webgl2');
  let renderer = '';
  if (gl) {
    const info = gl.getExtension('WEBGL_debug_renderer_info');
    renderer = String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER) || '');
  }
  const coarse = matchMedia('(pointer: coarse)').matches;
  const fine = matchMedia('(any-pointer: fine)').matches;
  const pads = (navigator.getGamepads ? Array.from(navigator.getGamepads()) : []).filter(Boolean);
  const touchOnly = coarse && !fine && pads.length === 0;
  return {
    user_agent: navigator.userAgent,
    screen_width: window.screen.width,
    screen_height: window.screen.height,
    window_width: window.innerWidth,
    window_height: window.innerHeight,
    pixel_ratio: window.devicePixelRatio || 1,
    fps: Math.round((await frameRate(limits.measure_seconds)) * 10) / 10,
    webgl_renderer: renderer,
    webgl2: !!gl,
    touch_only: touchOnly,
    input: [touchOnly ? null : 'keyboard', pads.length ? 'gamepad' : null].filter(Boolean).join('+') || 'none',
  };
}

function passes(d, l) {
  return d.webgl2 && !d.touch_only && d.window_width >= l.min_width && d.window_height >= l.min_height && d.fps >= l.min_fps;
}

// --- The module, streamed with its real size ------------------------------------------------

let loading = null;
function loadModule() {
  if (loading) return loading;
  const bar = document.getElementById('bar');
  const fill = bar.querySelector('.fill'), what = bar.querySelector('.what');
  bar.hidden = false;
  const mb = n => (n / 1e6).toFixed(1);
  loading = (async () => {
    // web/build writes the module's size beside it: the bytes after the browser has decoded
    // them (brotli or gzip on the wire), which is what the stream counts.
    const size = await fetch('./module.json').then(r => r.json()).then(j => j.wasm).catch(() => 0);
    state.total = size;
    const res = await fetch('./mbsc_bg.wasm');
    if (!res.ok || !res.body) throw new Error(`the game could not be loaded (${res.status})`);
    const reader = res.body.getReader();
    const counted = new ReadableStream({
      async pull(c) {
        const { done, value } = await reader.read();
        if (done) {
          fill.style.width = '100%';
          what.textContent = 'Preparing the game...';
          c.close();
          return;
        }
        state.loaded += value.byteLength;
        if (size) fill.style.width = `${Math.min(100, (100 * state.loaded) / size).toFixed(1)}%`;
        what.textContent = size ? `Loading the game: ${mb(state.loaded)} of ${mb(size)} MB` : `Loading the game: ${mb(state.loaded)} MB`;
        c.enqueue(value);
      },
    });
    // Compiled while it streams in.
    await init({ module_or_path: new Response(counted, { headers: { 'content-type': 'application/wasm' } }) });
    what.textContent = 'The game is ready.';
  })();
  return loading;
}

// --- Uploads --------------------------------------------------------------------------------

// The next upload of `items`: how many of the first it takes, up to `max` bytes of JSON (at
// least one), and its body. The uploads and the closing page's beacons both send these.
function batch(items, max) {
  let size = 2, n = 0;
  while (n < items.length) {
    const s = JSON.stringify(items[n]).length + 1;
    if (n > 0 && size + s > max) break;
    size += s; n += 1;
  }
  return { n, body: JSON.stringify(items.slice(0, n)) };
}

async function flush() {
  if (sending || refused || !token) return;
  sending = true;
  try {
    while (queue.length && !refused) {
      const { n, body } = batch(queue, MAX_BATCH);
      let res;
      try {
        res = await fetch(url('/api/upload', { token }), {
          method: 'POST', headers: { 'content-type': 'application/json' }, body,
        });
      } catch (e) {
        await new Promise(r => setTimeout(r, 1000));  // the server is away: again in a second
        continue;
      }
      if (res.ok) {
        queue.splice(0, n);
        acknowledged += n;
        keep();
      } else if (res.status >= 500 || res.status === 408 || res.status === 429) {
        await new Promise(r => setTimeout(r, 1000));
      } else {
        const why = (await res.json().catch(() => ({}))).error || res.statusText;
        refused = `${res.status}: ${why}`;
        console.error(`mbsc: the server refused an upload: ${refused}`);
        say(`The study server refused this page's recording (${esc(refused)}). Please tell the experimenter.`);
      }
    }
  } finally {
    sending = false;
  }
}

// The page is closing: the trial in flight is ended, `aborted`, as the native game ends it at
// exit, and what is not acknowledged goes out as beacons (the browser's quota for them is
// 64 kB in all; what does not fit stays in storage for the next visit).
function beacon() {
  if (!state.started) return;
  tellAttention();
  const items = JSON.parse(abort_in_flight());
  queue.push(...items);
  keep();
  if (!token || refused) return;
  let rest = queue.slice();
  while (rest.length) {
    const { n, body } = batch(rest, MAX_BEACON);
    const blob = new Blob([body], { type: 'application/json' });
    if (!navigator.sendBeacon(url('/api/upload', { token }), blob)) break;
    rest = rest.slice(n);
  }
}

// The page's attention since it opened, for each trial's row: seconds hidden, seconds out of
// focus (hidden included), full screen left.
const away = { hidden: 0, unfocused: 0, exits: 0, hiddenSince: null, blurredSince: null, wasFull: false };
const seconds = (since, t) => (since === null ? 0 : (t - since) / 1000);
function tellAttention() {
  if (!state.started) return;
  const t = performance.now();
  attention(away.hidden + seconds(away.hiddenSince, t), away.unfocused + seconds(away.blurredSince, t), away.exits);
}
document.addEventListener('visibilitychange', () => {
  const t = performance.now();
  if (document.visibilityState === 'hidden') away.hiddenSince ??= t;
  else if (away.hiddenSince !== null) { away.hidden += seconds(away.hiddenSince, t); away.hiddenSince = null; }
  tellAttention();
});
window.addEventListener('blur', () => { away.blurredSince ??= performance.now(); tellAttention(); });
window.addEventListener('focus', () => {
  if (away.blurredSince !== null) { away.unfocused += seconds(away.blurredSince, performance.now()); away.blurredSince = null; }
  tellAttention();
});
document.addEventListener('fullscreenchange', () => {
  if (document.fullscreenElement) away.wasFull = true;
  else if (away.wasFull) away.exits += 1;
  tellAttention();
});

// Hidden (another tab, or on the way to closing): the trial pauses, and what is queued is sent.
document.addEventListener('visibilitychange', () => {
  if (document.visibilityState === 'hidden' && state.started) {
    page_hidden();
    queue.push(...JSON.parse(take_uploads()));
    keep();
    flush();
  }
});
window.addEventListener('pagehide', beacon);
// Back from the browser's page cache after the trial was ended: start again.
window.addEventListener('pageshow', e => { if (e.persisted) location.reload(); });

async function finish() {
  if (completion) return;
  const r = await api('GET', '/api/finish', { token }).catch(() => null);
  if (r && r.ok) completion = r.json;
}

function tick() {
  tellAttention();
  const items = JSON.parse(take_uploads());
  if (items.length) {
    queue.push(...items);
    keep();
  }
  flush();
  const p = JSON.parse(progress());
  if (p.screen !== 'menu' && !cover.hidden && state.step === 'game') cover.hidden = true;
  if (p.error && p.screen === 'menu') {
    end('error', 'The study cannot go on', `<p>${esc(p.error)}</p><p>Please tell the experimenter.</p>`, null);
  }
  // Done: the protocol is over, all it recorded is acknowledged, and the server holds it whole.
  if (p.finished && !queue.length && !refused) {
    finish();
    if (completion) {
      state.done = true;
      state.link = completion.link;
      const link = completion.link
        ? `<p><a id="complete" href="${esc(completion.link)}">Continue to confirm your participation</a></p>` : '<p>You can close this page.</p>';
      say(`<p>Thank you: the study is over, and everything you flew has reached the lab.</p>${link}`);
    } else {
      say('<p>Thank you: the study is over. Checking that the lab has all of your flights...</p>');
    }
  } else if (p.finished) {
    say('<p>Thank you: the study is over. Sending the last of your flights to the lab, please keep this page open...</p>');
  }
  document.getElementById('link').textContent =
    queue.length ? `sending ${queue.length} pieces to the lab...` : '';
}

// --- The participant's way through ----------------------------------------------------------

// A small Markdown: headings, paragraphs, lists, bold, italics, links (the sheet is the lab's).
function markdown(text) {
  const inline = s => esc(s)
    .replace(/\*\*(.+?)\*\*/g, '<strong>$1</strong>')
    .replace(/\*(.+?)\*/g, '<em>$1</em>')
    .replace(/\[([^\]]+)\]\((https?:[^)\s]+)\)/g, '<a href="$2" target="_blank" rel="noopener">$1</a>');
  return text.trim().split(/\n\s*\n/).map(block => {
    const lines = block.split('\n');
    const h = block.match(/^(#{1,3})\s+(.*)$/);
    if (h && lines.length === 1) return `<h2>${inline(h[2])}</h2>`;
    if (lines.every(l => /^\s*[-*]\s+/.test(l))) return `<ul>${lines.map(l => `<li>${inline(l.replace(/^\s*[-*]\s+/, ''))}</li>`).join('')}</ul>`;
    if (lines.every(l => /^\s*\d+\.\s+/.test(l))) return `<ol>${lines.map(l => `<li>${inline(l.replace(/^\s*\d+\.\s+/, ''))}</li>`).join('')}</ol>`;
    return `<p>${lines.map(inline).join('<br>')}</p>`;
  }).join('\n');
}

const click = id => new Promise(resolve => document.getElementById(id).addEventListener('click', resolve, { once: true }));

async function consent(sheet) {
  const body = sheet.format === 'markdown' ? markdown(sheet.text) : sheet.text.trim().split(/\n\s*\n/).map(p => `<p>${esc(p)}</p>`).join('');
  show('consent', `<h1>Information and consent</h1><div class="sheet">${body}</div>
    <div class="buttons"><button id="agree" class="go">I agree</button><button id="decline">I do not agree</button></div>`);
  document.getElementById('agree').focus();
  const agreed = await Promise.race([click('agree').then(() => true), click('decline').then(() => false)]);
  if (!agreed) {
    const r = await api('POST', '/api/decline', { variant }, { consent_hash: sheet.hash });
    if (r.ok) end('no-consent', 'You chose not to take part', '<p>Thank you for considering the study. Nothing about you was recorded but this answer.</p>', r.json.link);
    else refusedVisit(r);
    return false;
  }
  return true;
}

async function fullscreen() {
  show('fullscreen', `<h1>Ready</h1><p>The study runs in full screen. Keep this page in front while you fly: the game pauses if you switch to another tab or window.</p>
    <div class="buttons"><button id="go" class="go">Go full screen and begin</button></div>`);
  document.getElementById('go').focus();
  await click('go');
  state.fullscreenAsked = true;
  try {
    await document.documentElement.requestFullscreen({ navigationUI: 'hide' });
  } catch (e) {
    console.warn(`mbsc: no full screen: ${e}`);  // the study goes on in the window
  }
}

async function main() {
  if (!participant || !study) {
    end('no-link', 'This page needs the study\'s link', '<p>Please open the study from the link the recruitment website gave you: it names you (<code>PROLIFIC_PID</code>) and the study.</p>', null);
    return;
  }
  await flush();
  let info;
  try {
    info = await api('GET', '/api/study', token ? { token } : {});
  } catch (e) {
    end('offline', 'The study server cannot be reached', '<p>Please check your connection and reload the page.</p>', null);
    return;
  }
  if (!info.ok) return refusedVisit(info);
  const limits = info.json.device;
  let device = null, consentHash = null;
  if (info.json.arrival === 'new') {
    show('check', '<h1>Checking your browser</h1><p>A moment, please: the study needs a computer with a keyboard or a gamepad, a large enough window and a smooth picture.</p>');
    device = await measureDevice(limits);
    state.device = device;
    if (!passes(device, limits)) {
      const r = await api('POST', '/api/refused', { variant }, device);
      const why = (r.json.why || r.json.error || '').split('; ').map(w => `<li>${esc(w)}</li>`).join('');
      end('incompatible-device', 'This device cannot run the study', `<ul class="why">${why}</ul>`, r.json.link);
      return;
    }
    loadModule();
    if (info.json.consent) {
      if (!(await consent(info.json.consent))) return;
      consentHash = info.json.consent.hash;
    }
  } else {
    loadModule();
  }
  const extra = { variant };
  if (token) extra.token = token;
  if (pilot) extra.pilot = pilot;
  const started = await api('POST', '/api/start', extra, { consent_hash: consentHash, device, platform: {
    study_id: platform.study_id || undefined, session_id: platform.session_id || undefined } });
  if (!started.ok) return refusedVisit(started);
  answer = started.json;
  token = answer.token;
  localStorage.setItem(`${place}:token`, token);
  if (answer.plan.now && answer.plan.now.Err) {
    end('closed', 'The study cannot go on', `<p>${esc(answer.plan.now.Err)}</p>`, null);
    return;
  }
  await flush();
  await fullscreen();
  show('loading', '<h1>Loading the game</h1><p>Almost there.</p>');
  try {
    await loadModule();
  } catch (e) {
    end('error', 'The game could not be loaded', `<p>${esc(e)}</p><p>Please reload the page.</p>`, null);
    return;
  }
  const options = { participant, variant: answer.variant, scene: answer.scene, plan: answer.plan,
                    attempt: answer.attempt, pilot: pilot || null, seed: seed ? Number(seed) : null };
  state.step = 'game';
  try {
    start(JSON.stringify(options));
  } catch (e) {
    // winit's event loop may hand control back by throwing: that is not an error.
    if (!String(e).includes('Using exceptions for control flow')) {
      end('error', 'The game could not start', `<p>${esc(e)}</p>`, null);
      throw e;
    }
  }
  state.started = true;
  canvas.focus();
  setInterval(tick, 250);
}

main();
