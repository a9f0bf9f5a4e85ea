// Service worker: the "Animate text with this GIF" context menu, on images (GIF, APNG, WebP)
// and videos (GIPHY and others serve their "GIFs" as MP4 in a <video>). It fetches the file
// (host permission, so no CORS trouble and no server), hands the bytes to the popup page
// through chrome.storage.local and opens that page in a tab.
const MENU_ID = 'wakey-animate-gif';
const MAX_BYTES = 20 * 1024 * 1024;

chrome.runtime.onInstalled.addListener(() => {
  chrome.contextMenus.create({ id: MENU_ID, title: 'Animate text with this GIF', contexts: ['image', 'video'] });
});

function toBase64(bytes) {
  let s = '';
  for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(s);
}

function nameOf(url) {
  try {
    const last = new URL(url).pathname.split('/').filter(Boolean).pop();
    return last && !url.startsWith('data:') ? decodeURIComponent(last) : 'image.gif';
  } catch {
    return 'image.gif';
  }
}

async function fetchGif(url) {
  const res = await fetch(url);
  if (!res.ok) throw new Error(`the image could not be fetched (HTTP ${res.status})`);
  const bytes = new Uint8Array(await res.arrayBuffer());
  if (bytes.length > MAX_BYTES) throw new Error('the image is larger than 20 MB');
  return bytes;
}

async function onMenu(info) {
  if (info.menuItemId !== MENU_ID || !info.srcUrl) return;
  let pending;
  try {
    const bytes = await fetchGif(info.srcUrl);
    pending = { name: nameOf(info.srcUrl), data: toBase64(bytes), at: Date.now() };
  } catch (e) {
    pending = { name: nameOf(info.srcUrl), error: String(e.message || e), at: Date.now() };
  }
  await chrome.storage.local.set({ pendingGif: pending });
  await chrome.tabs.create({ url: chrome.runtime.getURL('popup.html?from=menu') });
}

chrome.contextMenus.onClicked.addListener(onMenu);
// For the tests, which cannot click a context menu in headless Chromium.
globalThis.wakeyOnMenu = onMenu;
