// Two recordings of one participant, number by number: what the page sent the server and what
// `mbsc rehearse` recorded natively for the same pilot, ID, seed and scene (docs/online.md).
//   node web/e2e/compare.mjs BROWSER_DIR NATIVE_DIR [OUT.json]
// Every CSV file both folders hold is compared row by row and column by column (numbers by
// their difference, other cells for equality); every fitted model (models/*.ron) number by number
// in the order written. It prints one line per file and writes the whole as JSON.
import fs from 'node:fs';
import path from 'node:path';

function walk(dir, base = dir) {
  if (!fs.existsSync(dir)) return [];
  return fs.readdirSync(dir, { withFileTypes: true }).flatMap(e => {
    const p = path.join(dir, e.name);
    return e.isDirectory() ? walk(p, base) : [path.relative(base, p)];
  }).sort();
}

// The page's own columns (its attention: hidden, out of focus, full screen left), which a native
// recording leaves empty: set aside, not compared.
const PAGE_ONLY = ['hidden_seconds', 'unfocused_seconds', 'fullscreen_exits'];

function csv(file) {
  const [head, ...lines] = fs.readFileSync(file, 'utf8').split('\n').filter(Boolean);
  const all = head.split(',');
  const keep = all.map((c, i) => (PAGE_ONLY.includes(c) ? -1 : i)).filter(i => i >= 0);
  return { cols: keep.map(i => all[i]), rows: lines.map(l => { const r = l.split(','); return keep.map(i => r[i]); }) };
}

const isNumber = s => s !== '' && !Number.isNaN(Number(s));

// One column's differences, grown cell by cell.
function column() {
  return { cells: 0, differ: 0, maxAbs: 0, maxRel: 0, first: null };
}

function note(c, where, a, b) {
  c.cells++;
  if (a === b) return;
  c.differ++;
  if (isNumber(a) && isNumber(b)) {
    const d = Math.abs(Number(a) - Number(b));
    const scale = Math.max(Math.abs(Number(a)), Math.abs(Number(b)));
    c.maxAbs = Math.max(c.maxAbs, d);
    if (scale > 0) c.maxRel = Math.max(c.maxRel, d / scale);
  } else {
    c.maxAbs = Infinity;
  }
  if (!c.first) c.first = { ...where, browser: a, native: b };
}

function compareCsv(a, b) {
  const A = csv(a), B = csv(b);
  const out = { rows: [A.rows.length, B.rows.length], sameColumns: A.cols.join() === B.cols.join(), identicalRows: 0, columns: {} };
  if (!out.sameColumns) return out;
  const trialCol = A.cols.indexOf('trial'), stepCol = A.cols.indexOf('step');
  for (let r = 0; r < Math.min(A.rows.length, B.rows.length); r++) {
    const ra = A.rows[r], rb = B.rows[r];
    if (ra.join() === rb.join()) out.identicalRows++;
    const where = { row: r, trial: ra[trialCol], step: stepCol >= 0 ? ra[stepCol] : undefined };
    A.cols.forEach((name, i) => note(out.columns[name] ??= column(), where, ra[i], rb[i]));
  }
  for (const [name, c] of Object.entries(out.columns)) if (!c.differ) delete out.columns[name];
  return out;
}

function compareNumbers(a, b) {
  const nums = f => fs.readFileSync(f, 'utf8').match(/-?\d+(\.\d+)?([eE][-+]?\d+)?/g) ?? [];
  const A = nums(a), B = nums(b);
  const c = column();
  for (let i = 0; i < Math.min(A.length, B.length); i++) note(c, { number: i }, A[i], B[i]);
  return { numbers: [A.length, B.length], ...c };
}

export function compareRecordings(browserDir, nativeDir) {
  const inBrowser = walk(browserDir), inNative = walk(nativeDir);
  const files = inBrowser.filter(f => inNative.includes(f));
  const result = { browser: browserDir, native: nativeDir, files: {} };
  for (const f of files) {
    const a = path.join(browserDir, f), b = path.join(nativeDir, f);
    if (f.endsWith('.csv')) result.files[f] = compareCsv(a, b);
    // The fitted models (participant.ron names the folder it was written in).
    else if (f.startsWith('models') && f.endsWith('.ron')) result.files[f] = compareNumbers(a, b);
  }
  result.onlyBrowser = inBrowser.filter(f => !files.includes(f));
  result.onlyNative = inNative.filter(f => !files.includes(f));
  return result;
}

// One line per file: rows, identical rows, and the columns that differ with their largest gap.
export function summary(result) {
  const lines = [];
  for (const [f, r] of Object.entries(result.files)) {
    if (r.rows) {
      const cols = Object.entries(r.columns).map(([n, c]) => `${n} ${c.differ}/${c.cells} (max ${c.maxAbs.toPrecision(3)})`);
      lines.push(`${f}: rows ${r.rows[0]} browser, ${r.rows[1]} native; ${r.identicalRows} identical` +
        (r.sameColumns ? '' : '; THE COLUMNS DIFFER') + (cols.length ? `; differ: ${cols.join(', ')}` : ''));
    } else {
      lines.push(`${f}: ${r.numbers[0]} numbers browser, ${r.numbers[1]} native; ${r.differ} differ (max ${r.maxAbs.toPrecision(3)}, relative ${r.maxRel.toPrecision(3)})`);
    }
  }
  if (result.onlyBrowser.length) lines.push(`only in the browser's: ${result.onlyBrowser.join(', ')}`);
  if (result.onlyNative.length) lines.push(`only in the native: ${result.onlyNative.join(', ')}`);
  return lines;
}

if (process.argv[1] && path.resolve(process.argv[1]) === path.resolve(new URL(import.meta.url).pathname)) {
  const [b, n, out] = process.argv.slice(2);
  if (!b || !n) {
    console.error('usage: node web/e2e/compare.mjs BROWSER_DIR NATIVE_DIR [OUT.json]');
    process.exit(2);
  }
  const r = compareRecordings(b, n);
  for (const l of summary(r)) console.log(l);
  if (out) fs.writeFileSync(out, JSON.stringify(r, null, 1));
}
