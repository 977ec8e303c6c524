// What the browser tests and the load client share: their command line, and `mbsc serve`
// started on a port of loopback (0: a free one), resolved with its port once it listens.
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
