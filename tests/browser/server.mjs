// `wakey serve` for the web-app tests: the binary they run, a server on a free port, and the
// set-up most of them share (`openApp`).
import { execFileSync, spawn } from 'node:child_process';
import { existsSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { launch } from './chromium.mjs';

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

/** Waits until the web app on `page` has a preview and nothing is running (no preview on
 * its way, no busy overlay). */
export function idle(page, timeout = 60_000) {
  return page.waitForFunction(
    () => window.wakey.state.preview && !window.wakey.previewing() && !document.querySelector('#busy:not(.hidden)'),
    null,
    { timeout },
  );
}

/** The set-up most web-app tests share: a temporary folder with the bundled sample in it
 * (`sample.gif`, unless `sample: false`), `prepare(tmp)` for the test's own files, a server
 * over `tmp/data`, Chromium with a page of `viewport` (1280×800; `pageOptions` go to
 * `newPage`) whose script errors are collected in `errors` (an array of the caller's, or a new
 * one), the app loaded and, with `upload`
 * (the default when there is a sample), the sample uploaded. `dialogs: true` accepts every
 * confirm. `close()` stops it all and deletes the folder. */
export async function openApp(name, opts = {}) {
  const { sample = true, upload = sample, viewport = { width: 1280, height: 800 }, pageOptions = {}, dialogs = false, prepare } = opts;
  if (!existsSync(WAKEY)) throw new Error(`build the CLI first: cargo build --workspace --bin wakey (${WAKEY})`);
  const tmp = mkdtempSync(join(tmpdir(), `wakey-${name}-`));
  const app = { tmp, gif: join(tmp, 'sample.gif'), errors: opts.errors ?? [] };
  app.close = async () => {
    await app.browser?.close();
    app.server?.kill();
    rmSync(tmp, { recursive: true, force: true });
  };
  try {
    if (sample) execFileSync(WAKEY, ['sample', '-o', app.gif, '--quiet']);
    if (prepare) await prepare(tmp);
    const s = await startServer(join(tmp, 'data'));
    app.server = s.proc;
    app.url = s.url;
    app.browser = await launch();
    app.page = await app.browser.newPage({ viewport, ...pageOptions });
    app.page.on('pageerror', (e) => app.errors.push(String(e)));
    if (dialogs) app.page.on('dialog', (d) => d.accept());
    await app.page.goto(app.url);
    if (upload) {
      await app.page.setInputFiles('#gif-file', app.gif);
      await app.page.waitForFunction(() => document.querySelector('#gif-info').textContent.includes('frames'));
    }
  } catch (e) {
    await app.close();
    throw e;
  }
  return app;
}
