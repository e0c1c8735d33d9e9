// Shared by the browser tests (display.test.js, report.test.js): command-line arguments,
// playwright-core and Debian's Chromium, and the one launch with the flags that keep Chromium
// off outside hosts (/work/shared/notes/browser-tests.md: background networking, component
// update and sync off, or it reaches for outside hosts at start).
'use strict';
const fs = require('fs');
const os = require('os');
const path = require('path');

const CHROMIUM = '/usr/bin/chromium';
const NETWORK_FLAGS = ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
                       '--disable-background-networking', '--disable-component-update',
                       '--disable-sync'];

/// `--key value` pairs; every name in `required` must be given.
function parseArgs(argv, required) {
  const a = {};
  for (let i = 2; i < argv.length; i += 2) {
    if (!argv[i].startsWith('--')) throw new Error('unexpected argument ' + argv[i]);
    a[argv[i].slice(2)] = argv[i + 1];
  }
  for (const k of required) if (!a[k]) throw new Error('missing --' + k);
  return a;
}

/// playwright-core's chromium, or exit 1 saying what is missing.
function loadChromium() {
  let chromium;
  try {
    ({ chromium } = require(path.join(__dirname, 'node_modules', 'playwright-core')));
  } catch (e) {
    console.error('FAIL: playwright-core is not installed in tests/browser: run ' +
                  '`npm ci` there (deploy/test.sh does it)');
    process.exit(1);
  }
  if (!fs.existsSync(CHROMIUM)) {
    console.error('FAIL: ' + CHROMIUM + ' is missing: apt-get install chromium ' +
                  '(deploy/debian-packages.txt; deploy/test.sh installs it)');
    process.exit(1);
  }
  return chromium;
}

/// A headless persistent context on a fresh profile directory (ctx.tmpDir, for the caller to
/// remove); `extraArgs` are added to the network flags, never instead of them.
async function launch(chromium, prefix, viewport, extraArgs = []) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), prefix));
  const ctx = await chromium.launchPersistentContext(dir, {
    executablePath: CHROMIUM, headless: true, viewport, args: [...NETWORK_FLAGS, ...extraArgs],
  });
  ctx.tmpDir = dir;
  return ctx;
}

module.exports = { parseArgs, loadChromium, launch };
