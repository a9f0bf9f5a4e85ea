// `wakey serve` for the web-app tests: the binary they run and a server on a free port.
import { spawn } from 'node:child_process';
import { resolve, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
// WAKEY_BIN picks another build (e.g. target/release/wakey).
export const WAKEY = process.env.WAKEY_BIN || resolve(here, '../../target/debug/wakey');

/** Starts `wakey serve` on a free loopback port with its data in `dataDir` (and `extra`
 * flags); resolves to the process and the URL it prints on its first line. */
export function startServer(dataDir, extra = []) {
  return new Promise((ok, fail) => {
    const p = spawn(WAKEY, ['serve', '--port', '0', '--data-dir', dataDir, ...extra], { stdio: ['ignore', 'pipe', 'inherit'] });
    let out = '';
    p.stdout.on('data', (d) => {
      out += d;
      if (out.includes('\n')) ok({ proc: p, url: out.split('\n')[0].trim() });
    });
    p.on('exit', (code) => fail(new Error(`wakey serve exited with ${code}`)));
  });
}
