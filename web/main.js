// The page's side of the game in a browser (docs/online.md): the URL's options, the study
// server's answer, and the uploads. The game itself is the wasm module (src/view/web.rs);
// what it records arrives here as items (src/bookkeeping/outbox.rs), which go to the
// server in order, each until it is acknowledged. Unsent items are kept in the browser's
// storage, so a reload sends them first; the server takes a repeat as a repeat.
import init, { start, take_uploads, abort_in_flight, progress } from './mbsc.js';

const q = new URLSearchParams(location.search);
const participant = q.get('PROLIFIC_PID') || q.get('participant') || '';
const study = q.get('study') || '';
const variant = q.get('variant') || '';
const pilot = q.get('pilot');
const seed = q.get('seed');
const word = document.getElementById('word');
const canvas = document.getElementById('mbsc');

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

const state = { participant, get queued() { return queue.length; }, get acknowledged() { return acknowledged; },
                get refused() { return refused; }, progress: () => JSON.parse(progress()), started: false, done: false };
window.mbscPage = state;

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

// The first items, up to `max` bytes of JSON (at least one).
function batch(max) {
  let size = 2, n = 0;
  while (n < queue.length) {
    const s = JSON.stringify(queue[n]).length + 1;
    if (n > 0 && size + s > max) break;
    size += s; n += 1;
  }
  return n;
}

async function flush() {
  if (sending || refused || !token) return;
  sending = true;
  try {
    while (queue.length && !refused) {
      const n = batch(MAX_BATCH);
      let res;
      try {
        res = await fetch(url('/api/upload', { token }), {
          method: 'POST', headers: { 'content-type': 'application/json' },
          body: JSON.stringify(queue.slice(0, n)),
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
        say(`The study server refused this page's recording (${refused}). Please tell the experimenter.`);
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
  if (!answer) return;
  const items = JSON.parse(abort_in_flight());
  queue.push(...items);
  keep();
  if (!token || refused) return;
  let rest = queue.slice();
  while (rest.length) {
    let n = 0, size = 2;
    while (n < rest.length && (n === 0 || size + JSON.stringify(rest[n]).length + 1 <= MAX_BEACON)) {
      size += JSON.stringify(rest[n]).length + 1; n += 1;
    }
    const blob = new Blob([JSON.stringify(rest.slice(0, n))], { type: 'application/json' });
    if (!navigator.sendBeacon(url('/api/upload', { token }), blob)) break;
    rest = rest.slice(n);
  }
}

// Hidden (another tab, or on the way to closing): what is queued is sent at once.
document.addEventListener('visibilitychange', () => {
  if (document.visibilityState === 'hidden' && answer) {
    queue.push(...JSON.parse(take_uploads()));
    keep();
    flush();
  }
});
window.addEventListener('pagehide', beacon);
// Back from the browser's page cache after the trial was ended: start again, with the offer.
window.addEventListener('pageshow', e => { if (e.persisted) location.reload(); });

function tick() {
  if (!answer) return;
  const items = JSON.parse(take_uploads());
  if (items.length) {
    queue.push(...items);
    keep();
  }
  flush();
  const p = JSON.parse(progress());
  // Done: the protocol is over and all it recorded is acknowledged (taken above, so nothing
  // is left in the game's outbox).
  state.done = p.finished && !queue.length && !refused && !sending;
  if (p.finished && !queue.length && !refused) {
    const link = answer.completion_url
      ? `<p><a id="complete" href="${answer.completion_url}">Continue to confirm your participation</a></p>` : '';
    say(`<p>Thank you: the study is over, and everything you flew has reached the lab.</p>${link}`);
  } else if (p.finished) {
    say('<p>Thank you: the study is over. Sending the last of your flights to the lab, please keep this page open...</p>');
  }
  document.getElementById('link').textContent =
    queue.length ? `sending ${queue.length} pieces to the lab...` : '';
}

async function main() {
  if (!participant || !study) {
    say('This page needs the link from the study: it names the participant (<code>PROLIFIC_PID</code>) and the study (<code>study</code>).');
    return;
  }
  await flush();
  const extra = { variant };
  if (token) extra.token = token;
  if (pilot) extra.pilot = pilot;
  let res;
  try {
    res = await fetch(url('/api/start', extra));
  } catch (e) {
    say('The study server cannot be reached. Please check your connection and reload the page.');
    return;
  }
  if (!res.ok) {
    const why = (await res.json().catch(() => ({}))).error || res.statusText;
    say(`The study cannot start: ${why}`);
    return;
  }
  answer = await res.json();
  token = answer.token;
  localStorage.setItem(`${place}:token`, token);
  await flush();
  await init();
  const options = { participant, variant: answer.variant, scene: answer.scene, plan: answer.plan,
                    attempt: answer.attempt, pilot: pilot || null, seed: seed ? Number(seed) : null };
  try {
    start(JSON.stringify(options));
  } catch (e) {
    // winit's event loop may hand control back by throwing: that is not an error.
    if (!String(e).includes('Using exceptions for control flow')) {
      say(`The game could not start: ${e}`);
      throw e;
    }
  }
  state.started = true;
  canvas.focus();
  setInterval(tick, 250);
}

main();
