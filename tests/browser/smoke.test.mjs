import { test } from 'node:test';
import assert from 'node:assert/strict';
import { launch } from './chromium.mjs';

test('headless Chromium renders a page', async () => {
  const browser = await launch();
  try {
    const page = await browser.newPage();
    await page.setContent('<p id="x">wakey</p>');
    assert.equal(await page.textContent('#x'), 'wakey');
  } finally {
    await browser.close();
  }
});
