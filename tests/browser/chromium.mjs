// Shared launcher for Debian's Chromium under Playwright. The flags keep
// Chromium off the network: this machine has none, and refused connections
// slow every start.
import { chromium } from 'playwright-core';
import { existsSync, mkdtempSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

export const CHROMIUM = process.env.WAKEY_CHROMIUM || '/usr/bin/chromium';

export const FLAGS = [
  '--headless=new',
  '--no-sandbox',
  '--disable-gpu',
  '--disable-quic',
  '--no-first-run',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
];

// WAKEY_WEB_LIVE=1 serves the web app's files from web/ as they are on disk instead of the
// copies compiled into the server binary (its headers, such as the CSP, are kept): for
// working on the app without rebuilding the server after every edit (WAKEY_WEB_DIR: another
// folder of those files, such as an older version to compare with).
const WEB = process.env.WAKEY_WEB_DIR || resolve(dirname(fileURLToPath(import.meta.url)), '../../web');
const WEB_FILES = /^\/(index\.html|app\.js|views\.js|engine-worker\.js|style\.css|icon\.svg)?$/;
export async function liveWeb(target) {
  if (process.env.WAKEY_WEB_LIVE !== '1') return;
  await target.route((u) => WEB_FILES.test(u.pathname), async (route) => {
    const res = await route.fetch();
    const name = new URL(route.request().url()).pathname.slice(1) || 'index.html';
    await route.fulfill({ response: res, body: readFileSync(join(WEB, name)) });
  });
}

/** A browser with an empty profile. */
export async function launch(extraArgs = []) {
  if (!existsSync(CHROMIUM)) throw new Error(`Chromium not found at ${CHROMIUM}; run scripts/setup.sh`);
  const browser = await chromium.launch({ executablePath: CHROMIUM, args: [...FLAGS, ...extraArgs] });
  if (process.env.WAKEY_WEB_LIVE === '1') {
    const newPage = browser.newPage.bind(browser);
    browser.newPage = async (...a) => { const p = await newPage(...a); await liveWeb(p); return p; };
  }
  return browser;
}

/** A persistent context, needed to load an unpacked extension. */
export async function launchPersistent(extraArgs = []) {
  if (!existsSync(CHROMIUM)) throw new Error(`Chromium not found at ${CHROMIUM}; run scripts/setup.sh`);
  const dir = mkdtempSync(join(tmpdir(), 'wakey-chromium-'));
  return chromium.launchPersistentContext(dir, {
    executablePath: CHROMIUM,
    headless: false, // --headless=new in FLAGS; extensions need the new headless mode
    args: [...FLAGS, ...extraArgs],
  });
}
