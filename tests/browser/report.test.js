#!/usr/bin/env node
// Browser test of `coteach report` (docs/report.md): simulate 3 demos, train, write the report,
// serve its directory from an HTTP server bound to 127.0.0.1 and load report.html in a headless
// Debian Chromium (playwright-core). Fails on any console error or page error, on any request
// to a host other than 127.0.0.1, on a failed or non-200 request, and on an image that did not
// decode. A full-page screenshot goes to --out.
//
//   node report.test.js --coteach EXE --out DIR
'use strict';
const fs = require('fs');
const path = require('path');
const http = require('http');
const { execFileSync } = require('child_process');

const { parseArgs, loadChromium, launch: launchChromium } = require('./browser_env');
const args = parseArgs(process.argv, ['coteach', 'out']);
const chromium = loadChromium();
fs.rmSync(args.out, { recursive: true, force: true });
fs.mkdirSync(args.out, { recursive: true });
const log = (...m) => console.log('[report]', ...m);
function check(cond, msg) { if (!cond) throw new Error('assertion failed: ' + msg); }

function coteach(...argv) {
  execFileSync(args.coteach, ['--log-level', 'warn', ...argv],
               { cwd: args.out, stdio: ['ignore', 'inherit', 'inherit'] });
}

const TYPES = { '.html': 'text/html; charset=utf-8', '.png': 'image/png',
                '.svg': 'image/svg+xml', '.css': 'text/css' };

/// A static file server for `root` on 127.0.0.1 (port chosen by the system).
function serve(root) {
  const server = http.createServer((req, res) => {
    const url = new URL(req.url, 'http://127.0.0.1');
    const file = path.normalize(path.join(root, decodeURIComponent(url.pathname)));
    if (!file.startsWith(root + path.sep) || !fs.existsSync(file) ||
        !fs.statSync(file).isFile()) {
      res.writeHead(404);
      res.end('not found');
      return;
    }
    res.writeHead(200, { 'Content-Type': TYPES[path.extname(file)] || 'application/octet-stream' });
    fs.createReadStream(file).pipe(res);
  });
  return new Promise((resolve) => server.listen(0, '127.0.0.1', () => resolve(server)));
}

function launch() {
  return launchChromium(chromium, 'report-', { width: 1280, height: 900 });
}

(async () => {
  let ctx = null;
  let server = null;
  try {
    coteach('simulate', '--demos', '3', '--seed', '1', '--out', 'data');
    coteach('train', 'data/manifest.yaml', '--out', 'policy.yaml');
    coteach('report', 'data/manifest.yaml', 'policy.yaml', '--out', 'site');
    const root = path.resolve(args.out, 'site');
    server = await serve(root);
    const port = server.address().port;
    ctx = await launch();
    const page = await ctx.newPage();
    const requests = [];
    const outside = [];
    const failed = [];
    const errors = [];
    page.on('request', (r) => {
      requests.push(r.url());
      const u = new URL(r.url());
      if (u.protocol !== 'data:' && u.hostname !== '127.0.0.1') outside.push(r.url());
    });
    page.on('requestfailed', (r) => failed.push(r.url() + ' ' + (r.failure() || {}).errorText));
    page.on('response', (r) => {
      if (r.status() !== 200) failed.push(r.url() + ' ' + r.status());
    });
    page.on('console', (m) => { if (m.type() === 'error') errors.push('console: ' + m.text()); });
    page.on('pageerror', (e) => errors.push('page error: ' + e.message));
    const url = `http://127.0.0.1:${port}/report.html`;
    const response = await page.goto(url, { waitUntil: 'load' });
    check(response && response.status() === 200, 'report.html served');
    await page.waitForLoadState('networkidle');
    const images = await page.$$eval('img', (imgs) => imgs.map((i) => ({
      src: i.getAttribute('src'), ok: i.complete && i.naturalWidth > 0 })));
    const sections = await page.$$eval('section', (s) => s.map((e) => e.id));
    await page.screenshot({ path: path.join(args.out, 'report.png'), fullPage: true });
    log(`${requests.length} requests, ${images.length} images, sections: ${sections.join(' ')}`);
    check(outside.length === 0, 'requests outside 127.0.0.1: ' + outside.join(', '));
    check(failed.length === 0, 'failed requests: ' + failed.join(', '));
    check(errors.length === 0, errors.join('; '));
    check(images.length >= 10, `at least 10 figures, got ${images.length}`);
    const broken = images.filter((i) => !i.ok).map((i) => i.src);
    check(broken.length === 0, 'images that did not load: ' + broken.join(', '));
    for (const id of ['overview', 'trajectories', 'closeup', 'histograms', 'taskspace',
                      'transitions', 'primitives', 'subgoals', 'evaluation']) {
      check(sections.includes(id), 'section ' + id);
    }
    // Every request was for the page or one of its figures.
    for (const r of requests) {
      check(r === url || r.startsWith(`http://127.0.0.1:${port}/figures/`), 'unexpected ' + r);
    }
    log('PASS');
  } catch (e) {
    console.error(`[report] FAIL: ${e.stack || e}`);
    process.exitCode = 1;
  } finally {
    if (ctx) {
      await ctx.close();
      fs.rmSync(ctx.tmpDir, { recursive: true, force: true });
    }
    if (server) server.close();
  }
})();
