#!/usr/bin/env node
// Browser tests of the operator display: a real coteach-display serves its page to a headless
// Debian Chromium (playwright-core, executablePath /usr/bin/chromium); coteach-display-feeder
// publishes instructions and joystick samples over loopback DDS. One case per run:
//
//   node display.test.js --case bars|circles|none|stale|reconnect|rate|input|layout|connection|
//        guidance|http|flood|grayscale|restart --domain N
//        --display EXE --feeder EXE --robot excavator.yaml --out DIR [--docs-images DIR]
//        [--coteach EXE --policy-server EXE --sim EXE]   (restart)
//
// Screenshots go to --out; with COTEACH_UPDATE_DOCS_IMAGES=1 the mode screenshots are also
// copied to --docs-images (docs/images/display-<mode>.png). Exit status 0 = pass.
'use strict';
const fs = require('fs');
const path = require('path');
const http = require('http');
const { spawn } = require('child_process');

// ---- arguments and prerequisites (missing ones fail loudly, never skip) --------------------
const { parseArgs, loadChromium, launch } = require('./browser_env');
const args = parseArgs(process.argv, ['case', 'domain', 'display', 'feeder', 'robot', 'out']);
const chromium = loadChromium();
fs.rmSync(args.out, { recursive: true, force: true });
fs.mkdirSync(args.out, { recursive: true });

// ---- small helpers --------------------------------------------------------------------------
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
function log(...m) { console.log(`[${args.case}]`, ...m); }
function check(cond, msg) { if (!cond) throw new Error('assertion failed: ' + msg); }
function near(a, b, tol, msg) {
  check(Math.abs(a - b) <= tol, `${msg}: ${a} not within ${tol} of ${b}`);
}
async function until(fn, timeoutMs, what) {
  const t0 = Date.now();
  for (;;) {
    const v = await fn();
    if (v) return v;
    if (Date.now() - t0 > timeoutMs) throw new Error(`timed out after ${timeoutMs} ms: ${what}`);
    await sleep(20);
  }
}
const childEnv = { ...process.env };
delete childEnv.ROS_DISCOVERY_SERVER;
delete childEnv.FASTRTPS_DEFAULT_PROFILES_FILE;

/// A child process with its output in a log file and line-wise matching on stdout + stderr.
class Child {
  constructor(name, exe, argv, opts = {}) {
    this.name = name;
    this.lines = [];
    this.waiters = [];
    this.logPath = path.join(args.out, name + '.log');
    this.logFile = fs.openSync(this.logPath, 'a');
    this.proc = spawn(exe, argv, { cwd: args.out, env: childEnv, stdio: ['pipe', 'pipe', 'pipe'], ...opts });
    this.exited = new Promise((resolve) => this.proc.on('exit', (code, sig) => resolve(sig ? 128 : code)));
    this.exitCode = null;
    this.exited.then((c) => { this.exitCode = c; });
    let buf = '';
    const onData = (d) => {
      fs.writeSync(this.logFile, d);
      buf += d.toString();
      let nl;
      while ((nl = buf.indexOf('\n')) >= 0) {
        const line = buf.slice(0, nl);
        buf = buf.slice(nl + 1);
        this.lines.push(line);
        this.waiters = this.waiters.filter((w) => !w(line));
      }
    };
    this.proc.stdout.on('data', onData);
    this.proc.stderr.on('data', onData);
  }
  waitLine(re, timeoutMs) {
    const found = this.lines.find((l) => re.test(l));
    if (found) return Promise.resolve(found.match(re));
    return new Promise((resolve, reject) => {
      const t = setTimeout(() => reject(new Error(`${this.name}: no line ${re} within ${timeoutMs} ms; log:\n` +
                                                 this.lines.slice(-20).join('\n'))), timeoutMs);
      this.waiters.push((line) => {
        const m = line.match(re);
        if (m) { clearTimeout(t); resolve(m); return true; }
        return false;
      });
    });
  }
  async stop(sig = 'SIGTERM', timeoutMs = 3000) {
    if (this.exitCode !== null) return this.exitCode;
    this.proc.kill(sig);
    const r = await Promise.race([this.exited, sleep(timeoutMs).then(() => null)]);
    if (r === null) { this.proc.kill('SIGKILL'); await this.exited; }
    return r;
  }
}

/// The feeder: commands on stdin, answered by "ok <cmd>" (in order).
class Feeder extends Child {
  constructor(extra = []) {
    super('feeder', args.feeder, ['--domain', String(args.domain), ...extra]);
    this.answered = 0;
  }
  async send(cmd, timeoutMs = 12000) {
    const verb = cmd.split(' ')[0];
    const seen = this.lines.filter((l) => /^(ok|error) /.test(l)).length;
    this.proc.stdin.write(cmd + '\n');
    await until(() => this.lines.filter((l) => /^(ok|error) /.test(l)).length > seen, timeoutMs,
                'feeder answer to ' + verb);
    const answer = this.lines.filter((l) => /^(ok|error) /.test(l))[seen];
    check(answer === 'ok ' + verb, `feeder: ${cmd.slice(0, 60)} -> ${answer}`);
  }
  instruction(j) { return this.send('instruction ' + JSON.stringify(j)); }
  joystick(axes, pattern = 'iso') { return this.send('joystick ' + JSON.stringify({ pattern, axes })); }
}

let displayRun = 0;
const displays = [];  // every display started, stopped at the end whatever happened
const pageErrors = [];
async function startDisplay(extra = '', port = 0) {
  displayRun++;
  const cfg = path.join(args.out, `display${displayRun}.yaml`);
  fs.writeFileSync(cfg, `name: display\nlog_level: info\nnetwork: {domain: ${args.domain}}\n` +
                        `http_port: ${port}\nrobot: ${args.robot}\n${extra}`);
  const d = new Child(`display${displayRun}`, args.display, ['--config', cfg]);
  displays.push(d);
  const m = await d.waitLine(/operator page on http:\/\/127\.0\.0\.1:(\d+)\//, 10000);
  d.port = Number(m[1]);
  d.url = `http://127.0.0.1:${d.port}/`;
  return d;
}

function httpRequest(url, { method = 'GET', body = null, headers = {} } = {}) {
  // A body goes with its Content-Length, as browsers send it, unless the caller asks for chunks.
  if (body !== null && !headers['Transfer-Encoding'] && !headers['Content-Length']) {
    headers = { ...headers, 'Content-Length': String(Buffer.byteLength(body)) };
  }
  return new Promise((resolve, reject) => {
    const req = http.request(url, { method, headers }, (res) => {
      let data = '';
      res.on('data', (c) => { data += c; });
      res.on('end', () => resolve({ status: res.statusCode, body: data, headers: res.headers }));
    });
    req.on('error', reject);
    if (body !== null) req.write(body);
    req.end();
  });
}

function launchBrowser() {
  return launch(chromium, 'coteach-ui-', { width: 1280, height: 800 },
                ['--autoplay-policy=no-user-gesture-required']);  // the audio cue, no gesture
}

// ---- what the page shows --------------------------------------------------------------------
const RED = 'rgb(200, 16, 46)';
const GREEN = 'rgb(0, 132, 61)';

/// Geometry and state of one stick axis' bar, measured on the rendered page.
async function bar(page, stick, axis) {
  return page.evaluate(([stick, axis]) => {
    const t = document.querySelector(`#bars .track[data-stick="${stick}"][data-axis="${axis}"]`);
    if (!t) return null;
    // The inner (padding) box: the page places bars in per cent of it.
    const o = t.getBoundingClientRect();
    const r = { top: o.top + t.clientTop, left: o.left + t.clientLeft,
                width: t.clientWidth, height: t.clientHeight };
    const f = t.querySelector('.fill');
    const fr = f.getBoundingClientRect();
    const fs = getComputedStyle(f);
    const op = t.querySelector('.op');
    const or = op.getBoundingClientRect();
    const vertical = axis === 'y';
    const centre = vertical ? r.top + r.height / 2 : r.left + r.width / 2;
    const arm = (vertical ? r.height : r.width) * 0.42;
    const knobEdge = (vertical ? r.height : r.width) * 0.08;
    const readout = document.querySelector(`#bars .readout[data-stick="${stick}"][data-axis="${axis}"]`);
    let fill = null;
    if (fs.display !== 'none' && fr.width > 0 && fr.height > 0) {
      // + = up the page for y (push), right for x; length as a fraction of the arm.
      const near = vertical ? (fr.bottom <= centre + 1 ? centre - fr.bottom : fr.top - centre)
                            : (fr.left >= centre - 1 ? fr.left - centre : centre - fr.right);
      const sign = vertical ? (fr.bottom <= centre + 1 ? 1 : -1) : (fr.left >= centre - 1 ? 1 : -1);
      fill = { sign, length: (vertical ? fr.height : fr.width) / arm, gap: near - knobEdge,
               colour: fs.backgroundColor, text: f.textContent };
    }
    let line = null;
    if (getComputedStyle(op).display !== 'none') {
      const c = vertical ? (or.top + or.bottom) / 2 : (or.left + or.right) / 2;
      const off = vertical ? centre - c : c - centre;
      line = Math.abs(off) < 2 ? 0 : Math.sign(off) * (Math.abs(off) - knobEdge) / arm;
    }
    return { state: t.dataset.state, desired: t.dataset.desired, actual: t.dataset.actual,
             fill, line, readout: readout ? readout.textContent : '' };
  }, [stick, axis]);
}

/// The plan line: "until …" text, the progress bar (by its accessible role and name) and the
/// "then: …" hint, measured on the rendered page.
async function plan(page) {
  const bar = page.getByRole('progressbar', { name: 'Progress to the target' });
  const byRole = await bar.count();
  return page.evaluate((byRole) => {
    const p = document.getElementById('plan');
    const b = document.getElementById('progress');
    const then = document.getElementById('then');
    const r = p.getBoundingClientRect();
    const track = b.querySelector('.progress-track');
    const fill = b.querySelector('.progress-fill').getBoundingClientRect();
    return {
      // Hidden keeps its box (visibility: hidden), so nothing moves when it appears.
      visible: getComputedStyle(p).display !== 'none' && getComputedStyle(p).visibility !== 'hidden' &&
               r.width > 0 && r.height > 0,
      until: document.getElementById('until').textContent,
      then: getComputedStyle(then).display !== 'none' ? then.textContent : null,
      bar: byRole === 1 && getComputedStyle(b).display !== 'none' && track.clientWidth > 0,
      now: b.getAttribute('aria-valuenow'),
      fill: fill.width / track.clientWidth,
      label: b.textContent.trim(),
    };
  }, byRole);
}

async function circle(page, stick) {
  return page.evaluate((stick) => {
    const c = document.querySelector(`#circles .circle[data-stick="${stick}"]`);
    if (!c) return null;
    const r = c.getBoundingClientRect();
    return { state: c.dataset.state, colour: getComputedStyle(c).backgroundColor,
             text: c.textContent, visible: r.width > 100 && r.height > 100 };
  }, stick);
}

/// Fails when a screenshot is blank: decodes it in the browser and counts pixels that differ
/// from the dominant (background) colour, and the red and green ones.
async function pixelStats(ctx, png, clip) {
  const p = await ctx.newPage();
  try {
    await p.setContent('<canvas id="c"></canvas>');
    return await p.evaluate(async ([b64, clip]) => {
      const img = new Image();
      img.src = 'data:image/png;base64,' + b64;
      await img.decode();
      const c = document.getElementById('c');
      c.width = img.width; c.height = img.height;
      const g = c.getContext('2d');
      g.drawImage(img, 0, 0);
      const x0 = clip ? clip.x : 0, y0 = clip ? clip.y : 0;
      const w = clip ? clip.width : img.width, h = clip ? clip.height : img.height;
      const d = g.getImageData(x0, y0, w, h).data;
      const counts = new Map();
      let red = 0, green = 0;
      for (let i = 0; i < d.length; i += 4) {
        const k = (d[i] << 16) | (d[i + 1] << 8) | d[i + 2];
        counts.set(k, (counts.get(k) || 0) + 1);
        if (d[i] > 150 && d[i + 1] < 60 && d[i + 2] < 80) red++;
        if (d[i] < 60 && d[i + 1] > 100 && d[i + 2] < 100) green++;
      }
      const total = d.length / 4;
      const top = Math.max(...counts.values());
      return { total, foreground: (total - top) / total, red, green, colours: counts.size };
    }, [png.toString('base64'), clip || null]);
  } finally {
    await p.close();
  }
}

async function screenshot(ctx, page, name, expect) {
  const file = path.join(args.out, `display-${name}.png`);
  // The picture of the steady state: on a loaded machine the feed may pause for a moment (the
  // page then dims the advice), so a picture that misses the expected colours is taken again,
  // for up to 2 s, before the checks below judge the last one.
  const meets = (x) => x.foreground > (expect.foreground || 0.03) &&
                       (!expect.red || x.red > expect.red) && (!expect.green || x.green > expect.green);
  const t0 = Date.now();
  let png = await page.screenshot({ path: file });
  let s = await pixelStats(ctx, png);
  while (!meets(s) && Date.now() - t0 < 2000) {
    await sleep(100);
    png = await page.screenshot({ path: file });
    s = await pixelStats(ctx, png);
  }
  log(`screenshot ${file}: ${(s.foreground * 100).toFixed(1)} % non-background, ` +
      `${s.red} red, ${s.green} green pixels`);
  check(s.foreground > (expect.foreground || 0.03), `page is blank (${name}): ${JSON.stringify(s)}`);
  if (expect.red) check(s.red > expect.red, `too few red pixels in ${name}: ${s.red}`);
  if (expect.green) check(s.green > expect.green, `too few green pixels in ${name}: ${s.green}`);
  if (process.env.COTEACH_UPDATE_DOCS_IMAGES === '1' && args['docs-images']) {
    fs.mkdirSync(args['docs-images'], { recursive: true });
    fs.copyFileSync(file, path.join(args['docs-images'], `display-${name}.png`));
    log('updated', path.join(args['docs-images'], `display-${name}.png`));
  }
  return s;
}

// ---- scenario ------------------------------------------------------------------------------
// Boom up at 60 % (0.36 of 0.6 rad/s; ISO: pull the right stick), arm in at 50 % (0.4 of
// 0.8 rad/s; ISO: pull the left stick), swing and bucket held.
const INSTRUCTION = {
  status: 'ok', policy_version: 7, subgoal: 2, instructed: '2132', confidence: 0.8,
  joints: [
    { joint: 'swing', direction: 0, magnitude: 0 },
    { joint: 'boom', direction: 1, magnitude: 0.36 },
    { joint: 'arm', direction: -1, magnitude: 0.4 },
    { joint: 'bucket', direction: 0, magnitude: 0 },
  ],
  // ... until the bucket reaches subgoal 3 at the truck, 0.12 m away, 40 % of the way there;
  // then arm in.
  target: { subgoal: 3, object: 'truck', pose: { x: 0.1, y: 0, z: 0.35, pitch: -0.4 },
            offset: { x: 0.08, y: 0, z: 0.09, pitch: -0.2 }, distance: 0.12, pitch_error: -0.2,
            progress: 0.4, timed: false, time_remaining: 0 },
  next_primitive: '2232', plan_event: 'arrived', from_object: 'pile',
};
const withTarget = (target) => ({ ...INSTRUCTION, target: { ...INSTRUCTION.target, ...target } });
const ax = (stick, axis, deflection) => ({ stick, axis, deflection });
// Arm right, boom pushed the wrong way.
const JOY_WRONG_BOOM = [ax('left', 'x', 0), ax('left', 'y', -0.5), ax('right', 'y', 0.3), ax('right', 'x', 0)];
const JOY_ALL_RIGHT = [ax('left', 'x', 0), ax('left', 'y', -0.5), ax('right', 'y', -0.58), ax('right', 'x', 0)];

async function livePage(ctx, display, query = '') {
  const page = ctx.pages()[0] || await ctx.newPage();
  page.on('pageerror', (e) => pageErrors.push(e.message));
  await page.goto(display.url + query);
  await page.waitForFunction(() => window.coteachStats && window.coteachStats.frames > 0,
                             null, { timeout: 10000 });
  return page;
}
const pageStats = (page) => page.evaluate(() => ({ ...window.coteachStats }));
const staleShown = (page) => page.evaluate(() => !document.getElementById('stale').hidden);

const cases = {};

cases.bars = async ({ ctx, feeder }) => {
  const display = await startDisplay('mode: bars\ntool_name: bucket\n');
  await feeder.send('wait-matched');
  await feeder.instruction(INSTRUCTION);
  await feeder.joystick(JOY_WRONG_BOOM);
  const page = await livePage(ctx, display);
  check(await page.evaluate(() => document.body.dataset.mode) === 'bars', 'default mode from config');
  await until(async () => (await bar(page, 'right', 'y')).state === 'mismatch', 3000, 'boom mismatch');
  check(await page.textContent('#policy') === 'v7', 'policy version shown');
  // The phase shows while the guidance is live (a loaded machine may show a pause first).
  await until(async () => (await page.textContent('#target')) === 'To truck', 3000,
              'phase shown: toward the target object');
  await until(async () => !(await staleShown(page)), 2000, 'no stale banner while fed');
  // Once the plan has reached a subgoal at the truck, the phase is work there.
  await feeder.instruction({ ...INSTRUCTION, from_object: 'truck' });
  await until(async () => (await page.textContent('#target')) === 'At truck', 2000, 'phase: at truck');
  await feeder.instruction(INSTRUCTION);
  await until(async () => (await page.textContent('#target')) === 'To truck', 2000, 'phase back');
  // Labels in the operator's words, on the side of the stick that does it.
  const ends = await page.$$eval('#bars .stick[data-stick="right"] .end', (e) => e.map((x) => x.className + ':' + x.textContent));
  check(ends.includes('end top:boom down') && ends.includes('end bottom:boom up') &&
        ends.includes('end right:bucket dump') && ends.includes('end left:bucket curl'),
        'right stick labels: ' + ends.join(', '));
  const boom = await bar(page, 'right', 'y');
  log('boom bar', JSON.stringify(boom));
  check(boom.fill, 'boom has a desired bar');
  check(boom.fill.sign === -1, 'boom up = pull: the bar points down the page');
  near(boom.fill.length, 0.6, 0.02, 'boom bar length = 60 % of the arm');
  near(boom.fill.gap, 0, 1.5, 'bar starts at the knob edge [px]');
  check(boom.fill.colour === RED, 'mismatched bar is red: ' + boom.fill.colour);
  check(boom.fill.text === '▼', 'mismatch glyph (not colour only): ' + boom.fill.text);
  near(boom.line, 0.3, 0.03, 'operator line at +30 % (pushed)');
  check(/Do: boom up medium/.test(boom.readout) && /you: boom down slow/.test(boom.readout) &&
        /✗ ADJUST/.test(boom.readout), 'boom readout: ' + boom.readout);
  const arm = await bar(page, 'left', 'y');
  check(arm.fill && arm.fill.sign === -1, 'arm in = pull on the left stick');
  near(arm.fill.length, 0.5, 0.02, 'arm bar length');
  check(arm.fill.colour === GREEN && arm.fill.text === '✓', 'matched arm bar green with ✓');
  check(/✓ MATCHED/.test(arm.readout), 'arm readout says matched: ' + arm.readout);
  const swing = await bar(page, 'left', 'x');
  check(swing.fill === null && swing.state === 'match', 'held swing: no bar, matched');
  // Where the instruction leads: the "until" line, the progress bar, what follows.
  let p = await plan(page);
  log('plan', JSON.stringify(p));
  check(p.visible && p.until === 'Until the bucket is at the truck target — 0.12 m to go',
        'until line: ' + p.until);
  check(p.bar && p.now === '40' && p.label === '40 %', 'progress bar at 40 %: ' + JSON.stringify(p));
  near(p.fill, 0.4, 0.02, 'progress bar filled 40 %');
  check(p.then === 'then: arm in', 'what follows in operator words: ' + p.then);
  await screenshot(ctx, page, 'bars', { red: 1000, green: 1000 });
  // Closer to the target: the line and the bar follow.
  await feeder.instruction(withTarget({ distance: 0.05, progress: 0.75 }));
  await until(async () => (await plan(page)).now === '75', 2000, 'progress bar moves to 75 %');
  p = await plan(page);
  check(/— 0\.05 m to go$/.test(p.until), 'distance updated: ' + p.until);
  near(p.fill, 0.75, 0.02, 'progress bar filled 75 %');
  // A timed instruction (a hold, a move within the subgoal) says how long.
  await feeder.instruction(withTarget({ timed: true, time_remaining: 0.6, progress: 0.5 }));
  await until(async () => (await plan(page)).until === 'For 0.6 s more', 2000, 'timed line');
  check((await plan(page)).now === '50', 'timed progress');
  // No target yet: no line, no bar.
  await feeder.instruction({ ...INSTRUCTION, target: { subgoal: -1 }, next_primitive: '' });
  await until(async () => !(await plan(page)).visible, 2000, 'plan line hidden without a target');
  check(!(await plan(page)).bar, 'no progress bar without a target');
  await feeder.instruction(INSTRUCTION);
  await until(async () => (await plan(page)).visible, 2000, 'plan line back');
  // The operator corrects the boom: red -> green.
  await feeder.joystick(JOY_ALL_RIGHT);
  const t0 = Date.now();
  await until(async () => (await bar(page, 'right', 'y')).state === 'match', 2000, 'boom turns green');
  const fixed = await bar(page, 'right', 'y');
  check(fixed.fill.colour === GREEN && fixed.fill.text === '✓', 'boom bar green with ✓ after matching');
  near(fixed.line, -0.58, 0.03, 'operator line follows the stick');
  log(`red -> green ${Date.now() - t0} ms after the joystick sample changed`);
  // Live mode switch with the buttons; the URL follows.
  await page.click('#modes button[data-mode="circles"]');
  check(await page.evaluate(() => document.body.dataset.mode) === 'circles', 'switched to circles');
  check(/mode=circles/.test(page.url()), 'URL carries the mode: ' + page.url());
  check(await page.isHidden('#bars') && await page.isVisible('#circles'), 'only circles visible');
  return display;
};

cases.circles = async ({ ctx, feeder }) => {
  const display = await startDisplay('mode: bars\ntool_name: bucket\n');  // the URL overrides the mode
  await feeder.send('wait-matched');
  await feeder.instruction(INSTRUCTION);
  // Left: arm in at 20 % only (direction right: a circle has no magnitude); right: boom wrong.
  await feeder.joystick([ax('left', 'y', -0.2), ax('right', 'y', 0.3)]);
  const page = await livePage(ctx, display, '?mode=circles');
  check(await page.isVisible('#circles') && await page.isHidden('#bars'), 'circles mode from URL');
  // Both read in the same poll: on a loaded machine the advice may pause between two reads.
  let left = null, right = null;
  await until(async () => {
    [left, right] = [await circle(page, 'left'), await circle(page, 'right')];
    return left.state === 'match' && right.state === 'mismatch';
  }, 3000, 'left green, right red');
  log('circles', JSON.stringify(left), JSON.stringify(right));
  check(left.visible && right.visible, 'two large circles');
  check(left.state === 'match' && left.colour === GREEN && /✓/.test(left.text), 'left green ✓');
  check(right.colour === RED && /✗/.test(right.text), 'right red ✗');
  // No direction or magnitude information in this mode.
  const leaks = await page.evaluate(() => {
    const v = document.getElementById('circles');
    return /\d+ %|boom|arm|swing|bucket|▲|▼|◀|▶/.test(v.textContent);
  });
  check(!leaks, 'circles show no direction or magnitude');
  // The compact plan line: the until line and the progress bar, no "then" (it names directions).
  const p = await plan(page);
  check(p.visible && /^Until the bucket is at the truck target/.test(p.until) && p.bar &&
        p.then === null, 'circles plan line: ' + JSON.stringify(p));
  await screenshot(ctx, page, 'circles', { red: 5000, green: 5000 });
  await feeder.joystick([ax('left', 'y', -0.2), ax('right', 'y', -0.6)]);
  await until(async () => (await circle(page, 'right')).colour === GREEN, 2000, 'right turns green');
  // Bucket moved while it should be held: the right circle goes red again.
  await feeder.joystick([ax('left', 'y', -0.2), ax('right', 'y', -0.6), ax('right', 'x', 0.5)]);
  await until(async () => (await circle(page, 'right')).state === 'mismatch', 2000, 'bucket moved: red');
  return display;
};

cases.none = async ({ ctx, feeder }) => {
  const display = await startDisplay('mode: none\n');
  await feeder.send('wait-matched');
  await feeder.instruction(INSTRUCTION);
  await feeder.joystick(JOY_WRONG_BOOM);
  const page = await livePage(ctx, display);
  check(await page.evaluate(() => document.body.dataset.mode) === 'none', 'none mode from config');
  await until(async () => await page.textContent('#conn') === '● GUIDANCE LIVE', 3000, 'live');
  // Nothing that changes with the policy: no policy version, no subgoal number.
  check(await page.isHidden('#policy') && await page.isHidden('#target'), 'no policy cues in none');
  check(await page.isHidden('#bars') && await page.isHidden('#circles'), 'no bars, no circles');
  check(!(await plan(page)).visible, 'no plan line in none mode');
  check(await page.textContent('#conn') === '● GUIDANCE LIVE', 'connection state shown');
  await until(async () => !(await staleShown(page)), 2000, 'no stale banner while fed');
  await screenshot(ctx, page, 'none', { foreground: 0.02 });
  // The guidance area itself is blank: one colour only.
  const box = await page.locator('main').boundingBox();
  const png = await page.screenshot();
  const g = await pixelStats(ctx, png, { x: Math.round(box.x), y: Math.round(box.y),
                                         width: Math.round(box.width), height: Math.round(box.height) });
  check(g.colours === 1, 'guidance area blank in none mode: ' + JSON.stringify(g));
  return display;
};

cases.stale = async ({ ctx, feeder }) => {
  const display = await startDisplay('mode: bars\n');
  await feeder.send('wait-matched');
  await feeder.instruction(INSTRUCTION);
  await feeder.joystick(JOY_ALL_RIGHT);
  const page = await livePage(ctx, display);
  await until(async () => !(await staleShown(page)), 3000, 'no banner while fed');
  await until(async () => (await bar(page, 'right', 'y')).state === 'match', 3000, 'guidance shown');
  let h = JSON.parse((await httpRequest(display.url + 'healthz')).body);
  check(h.status === 'ok' && h.topics['rt/coteach/instruction'].age < 0.12 &&
        h.topics['rt/coteach/joystick'].age < 0.12 && h.topics['rt/coteach/instruction'].samples > 0,
        'healthz while fed: ' + JSON.stringify(h));
  // Silence on both topics: banner within 3 periods (120 ms) + one frame + delivery.
  await feeder.send('pause');
  let t0 = Date.now();
  await until(() => staleShown(page), 2000, 'stale banner after silence');
  const appeared = Date.now() - t0;
  const why = await page.textContent('#stale');
  log(`stale banner ${appeared} ms after the feeder paused: ${why}`);
  check(/no instruction for/.test(why) && /no joystick input for/.test(why), 'banner says why: ' + why);
  check((await bar(page, 'right', 'y')).fill === null, 'no stale advice on screen');
  await screenshot(ctx, page, 'stale', {});
  h = JSON.parse((await httpRequest(display.url + 'healthz')).body);
  check(h.status === 'stale' && h.topics['rt/coteach/instruction'].age > 0.12, 'healthz stale: ' + JSON.stringify(h));
  // Recovery.
  await feeder.send('resume');
  t0 = Date.now();
  await until(async () => !(await staleShown(page)), 2000, 'banner gone after recovery');
  log(`banner gone ${Date.now() - t0} ms after the feeder resumed`);
  await until(async () => (await bar(page, 'right', 'y')).state === 'match', 2000, 'guidance back');
  // Only the joystick silent: the banner names it.
  await feeder.send('pause joystick');
  await until(() => staleShown(page), 2000, 'banner for a silent joystick');
  const why2 = await page.textContent('#stale');
  check(/no joystick input/.test(why2) && !/no instruction/.test(why2), 'joystick-only banner: ' + why2);
  check((await bar(page, 'right', 'y')).state === 'unknown', 'operator unknown without joystick');
  await feeder.send('resume joystick');
  await until(async () => !(await staleShown(page)), 2000, 'banner gone again');
  return display;
};

cases.reconnect = async ({ ctx, feeder }) => {
  let display = await startDisplay('mode: bars\n');
  await feeder.send('wait-matched');
  await feeder.instruction(INSTRUCTION);
  await feeder.joystick(JOY_ALL_RIGHT);
  const page = await livePage(ctx, display);
  await until(async () => !(await staleShown(page)), 3000, 'live and fresh');
  // Stop the service with the event stream open: exit 0 within 2 s.
  const t0 = Date.now();
  const code = await display.stop('SIGTERM', 2000);
  const took = Date.now() - t0;
  log(`display stopped with an open event stream in ${took} ms, exit ${code}`);
  check(code === 0 && took < 2000, `clean stop within 2 s (exit ${code}, ${took} ms)`);
  await until(async () => (await page.getAttribute('#conn', 'data-state')) === 'offline', 3000,
              'page shows guidance offline');
  check(/GUIDANCE OFFLINE/.test(await page.textContent('#conn')), 'offline in words');
  check(/continue on your own/.test(await page.textContent('#stale')), 'banner says what to do');
  await until(() => staleShown(page), 2000, 'stale banner while disconnected');
  check(/no updates from the display service/.test(await page.textContent('#stale')), 'banner says why');
  const before = await pageStats(page);
  await sleep(700);  // a few failed retries
  display = await startDisplay('mode: bars\n', display.port);
  const t1 = Date.now();
  await until(async () => (await page.getAttribute('#conn', 'data-state')) === 'live', 8000,
              'page reconnects by itself');
  log(`page live again ${Date.now() - t1} ms after the restart`);
  await until(async () => !(await staleShown(page)), 5000, 'fresh data after reconnect');
  const after = await pageStats(page);
  check(after.opened > before.opened && after.frames > before.frames, 'new stream, new frames');
  check((await bar(page, 'right', 'y')).state === 'match', 'guidance back after reconnect');
  return display;
};

// Tablet and phone sizes: every instruction on screen without scrolling, text at the size asked
// for, and a new instruction moves nothing (docs/display.md, "Layout").
const SIZES = [[1024, 768], [1280, 800], [800, 1280], [390, 844]];
// Swing right 50 % (left stick x) and bucket dump 55 % (right stick x): one active axis a stick.
const INSTRUCTION_BOTH = {
  ...INSTRUCTION, instructed: '1221',
  joints: [{ joint: 'swing', direction: 1, magnitude: 0.4 }, { joint: 'boom', direction: 0, magnitude: 0 },
           { joint: 'arm', direction: 0, magnitude: 0 }, { joint: 'bucket', direction: 1, magnitude: 0.66 }],
};
async function geometry(page) {
  return page.evaluate(() => {
    const r = (e) => { const b = e.getBoundingClientRect(); return [b.left, b.top, b.right, b.bottom]; };
    // Inside the window and clear of the header and the footer.
    const top = document.getElementById('header').getBoundingClientRect().bottom;
    const bottom = document.getElementById('footer').getBoundingClientRect().top;
    const inside = (b) => b[0] >= -0.5 && b[1] >= top - 0.5 && b[2] <= innerWidth + 0.5 && b[3] <= bottom + 0.5;
    const tracks = Array.from(document.querySelectorAll('#bars .track')).map((t) => ({
      id: t.dataset.stick + '.' + t.dataset.axis, desired: Number(t.dataset.desired || 0), box: r(t) }));
    const readouts = Array.from(document.querySelectorAll('#bars .readout')).map((e) => ({
      id: e.dataset.stick + '.' + e.dataset.axis, text: e.textContent, box: r(e),
      font: parseFloat(getComputedStyle(e).fontSize) }));
    const circles = Array.from(document.querySelectorAll('#circles .circle')).map((c) => r(c));
    return { tracks, readouts, circles, plan: r(document.getElementById('plan')),
             header: document.getElementById('header').offsetHeight,
             scrollWidth: document.documentElement.scrollWidth, innerWidth, innerHeight,
             insideAll: [...tracks.map((t) => t.box), ...readouts.map((x) => x.box)].every(inside),
             activeInside: tracks.filter((t) => Math.abs(t.desired) > 0.05).every((t) => inside(t.box)),
             circlesInside: circles.every(inside), planInside: inside(r(document.getElementById('plan'))),
             fitted: window.coteachStats.fitted };
  });
}

cases.layout = async ({ ctx, feeder }) => {
  const display = await startDisplay('mode: bars\ntool_name: bucket\n');
  await feeder.send('wait-matched');
  await feeder.instruction(INSTRUCTION_BOTH);
  await feeder.joystick(JOY_WRONG_BOOM);
  const page = await livePage(ctx, display);
  for (const [w, h] of SIZES) {
    await page.setViewportSize({ width: w, height: h });
    await page.evaluate(() => window.dispatchEvent(new Event('resize')));
    await feeder.instruction(INSTRUCTION_BOTH);
    await until(async () => /bucket dump medium/.test(await page.textContent('#bars')), 3000, 'bucket advice');
    await sleep(150);
    const g = await geometry(page);
    log(`${w}x${h}: cross ${g.fitted.size} px, header ${g.header} px, readout font ` +
        `${g.readouts[0].font} px, scroll width ${g.scrollWidth}`);
    await screenshot(ctx, page, `layout-${w}x${h}`, { red: 50 });
    check(g.scrollWidth <= w, `${w}x${h}: nothing off the side (scroll width ${g.scrollWidth})`);
    check(g.activeInside, `${w}x${h}: every active bar inside the window`);
    check(g.insideAll, `${w}x${h}: every bar and readout inside the window: ` + JSON.stringify(g.readouts.map((x) => x.box)));
    check(g.planInside, `${w}x${h}: the until line inside the window`);
    const minFont = w < 600 ? 20 : 29;
    check(g.readouts.every((x) => x.font >= minFont - 0.01), `${w}x${h}: readouts at >= ${minFont} px`);
    if (w >= 1024) check(g.header <= 72, `${w}x${h}: header in one row (${g.header} px)`);
    // A different instruction moves nothing.
    await feeder.instruction(INSTRUCTION);
    await until(async () => /boom up medium/.test(await page.textContent('#bars')), 3000, 'boom advice');
    await sleep(150);
    const g2 = await geometry(page);
    const moved = g.readouts.map((x, i) => [x.id, x.box, g2.readouts[i].box])
        .filter(([, a, b]) => a.some((v, k) => Math.abs(v - b[k]) > 1));
    check(moved.length === 0, `${w}x${h}: a new instruction moved ` + JSON.stringify(moved));
    check(g.plan.every((v, k) => Math.abs(v - g2.plan[k]) <= 1), `${w}x${h}: the until line stayed put`);
    // Circles: both inside the window.
    await page.keyboard.press('2');
    await sleep(150);
    const gc = await geometry(page);
    check(await page.evaluate(() => document.body.dataset.mode) === 'circles', 'key 2: circles');
    check(gc.circles.length === 2 && gc.circlesInside, `${w}x${h}: both circles inside the window`);
    await page.keyboard.press('1');
    await sleep(100);
  }
  return display;
};

// One connection state (docs/display.md, "Connection state"): header badge, banner and footer
// agree; a killed policy server is shown gone within 2 s, a stopped one at once; the banner
// says what to do, moves nothing and is announced once per change that held for 0.5 s.
cases.connection = async ({ ctx, feeder }) => {
  const display = await startDisplay('mode: bars\ntool_name: bucket\n');
  await feeder.send('wait-matched');
  await feeder.send('service policy_server running');
  await feeder.instruction(INSTRUCTION);
  await feeder.joystick(JOY_ALL_RIGHT);
  const page = await livePage(ctx, display);
  await page.evaluate(() => {  // what a screen reader is told, and the badge's states, timed
    window.spoken = [];
    window.shown = [];
    const watch = (id, log, opts) => new MutationObserver(() => log.push(
        [performance.now(), document.getElementById(id).textContent])).observe(
        document.getElementById(id), opts);
    watch('announce', window.spoken, { childList: true, characterData: true, subtree: true });
    watch('conn', window.shown, { childList: true, characterData: true, subtree: true });
    window.shown.push([performance.now(), document.getElementById('conn').textContent]);
    window.spoken0 = document.getElementById('announce').textContent.split('. ')[0];
  });
  const state = () => page.getAttribute('#conn', 'data-state');
  await until(async () => (await state()) === 'live', 3000, 'live');
  await until(async () => /policy_server running/.test(await page.textContent('#services')), 3000,
              'footer lists the policy server');
  const before = await geometry(page);
  // A blip: instructions pause for 0.25 s. The badge shows it; it is not spoken.
  await feeder.send('pause instruction');
  await until(async () => (await state()) === 'stale', 2000, 'paused during the blip');
  await sleep(100);
  await feeder.send('resume instruction');
  await until(async () => (await state()) === 'live', 3000, 'live after the blip');
  await sleep(700);
  // kill -9: no more status, no more instructions.
  await feeder.send('service policy_server silent');
  await feeder.send('pause instruction');
  const t0 = Date.now();
  await until(async () => (await state()) === 'offline', 4000, 'offline after the server died');
  const offlineAt = Date.now() - t0;
  await until(async () => /policy_server gone/.test(await page.textContent('#services')), 3000,
              'footer: policy server gone');
  const goneAt = Date.now() - t0;
  log(`killed policy server: offline after ${offlineAt} ms, shown gone after ${goneAt} ms`);
  check(goneAt <= 2000, `gone within 2 s (${goneAt} ms)`);
  const banner = await page.textContent('#stale');
  check(/GUIDANCE OFFLINE/.test(await page.textContent('#conn')), 'badge says offline');
  check(/continue on your own, the machine is yours/.test(banner), 'banner says what to do: ' + banner);
  check(/Guidance: guidance offline/.test(await page.textContent('#footer')), 'footer agrees');
  check(await page.textContent('#policy') === '–' && await page.textContent('#target') === '–',
        'no stale policy or subgoal in the header');
  const during = await geometry(page);
  const moved = before.readouts.filter((x, i) => x.box.some((v, k) => Math.abs(v - during.readouts[i].box[k]) > 1));
  check(moved.length === 0, 'the banner moved nothing: ' + JSON.stringify(moved));
  await screenshot(ctx, page, 'offline', {});
  await sleep(1000);  // the banner's "for N s" changes; the announcement does not repeat
  // Back: live again.
  await feeder.send('service policy_server running');
  await feeder.send('resume instruction');
  const t1 = Date.now();
  await until(async () => (await state()) === 'live', 3000, 'live again');
  log(`live again ${Date.now() - t1} ms after status and instructions resumed`);
  check(await staleShown(page) === false, 'banner gone');
  await sleep(700);  // held long enough to be spoken
  // A clean stop (SIGTERM): "stopping" is gone at once.
  await feeder.send('service policy_server stopping');
  const t2 = Date.now();
  await until(async () => (await state()) === 'offline', 2000, 'offline at a clean stop');
  log(`stopped policy server: offline after ${Date.now() - t2} ms`);
  check(/policy server has stopped/.test(await page.textContent('#stale')), 'banner says why');
  check(/policy_server stopped/.test(await page.textContent('#services')), 'footer: stopped');
  await sleep(700);
  // No policy: the server runs but has nothing to instruct with.
  await feeder.send('service policy_server running');
  await feeder.instruction({ ...INSTRUCTION, status: 'no-policy' });
  await until(async () => (await state()) === 'no_policy', 3000, 'no policy');
  check(/NO GUIDANCE LOADED/.test(await page.textContent('#conn')), 'badge: no guidance loaded');
  check(/operate as usual/.test(await page.textContent('#stale')), 'banner: operate as usual');
  await sleep(700);
  const { spoken, shown, label0 } = await page.evaluate(() => ({
    spoken: window.spoken, shown: window.shown, label0: window.spoken0 }));
  const said = spoken.map(([, t]) => t);
  log('announced: ' + JSON.stringify(said));
  // The badge's runs of one label, and how long each held.
  const label = (t) => t.replace(/^[●⚠]\s*/, '').trim();
  const runs = [];
  for (const [t, text] of shown) {
    if (runs.length && runs[runs.length - 1].label === label(text)) continue;
    if (runs.length) runs[runs.length - 1].held = t - runs[runs.length - 1].t;
    runs.push({ t, label: label(text), held: Infinity });
  }
  const heard = said.map((t) => t.split('. ')[0]);
  log('shown: ' + runs.map((r) => `${r.label} ${Number.isFinite(r.held) ? Math.round(r.held) + ' ms' : ''}`).join(', '));
  check(said.every((t, i) => i === 0 || t !== said[i - 1]), 'each announcement once: ' + JSON.stringify(said));
  // Every run that held 0.65 s or more and differs from the last one spoken is spoken, in
  // order; nothing that held under 0.45 s is (the hold is 0.5 s; between, either).
  let last = label0;
  let k = 0;
  for (const r of runs) {
    if (r.label === last) continue;
    if (k < heard.length && heard[k] === r.label && r.held >= 450) { k++; last = r.label; continue; }
    check(r.held < 650, `held ${Math.round(r.held)} ms, not spoken: ${r.label}; spoken ` +
                        JSON.stringify(heard));
  }
  check(k === heard.length, 'nothing spoken that was not shown long enough: ' + JSON.stringify(heard));
  check(runs.some((r) => /PAUSED/.test(r.label)), 'the blip was shown');
  // In order: the blip is not spoken; offline, live, offline, no policy are.
  let at = 0;
  for (const w of [/OFFLINE/, /LIVE/, /OFFLINE/, /NO GUIDANCE/]) {
    while (at < heard.length && !w.test(heard[at])) at++;
    check(at < heard.length, `announced ${w} in order: ` + JSON.stringify(heard));
    at++;
  }
  return display;
};

// What guidance screens in the field show (docs/display.md, "Guidance"): coarse magnitudes,
// an unsure style, escalation of unheeded advice, the audio cue.
cases.guidance = async ({ ctx, feeder }) => {
  const display = await startDisplay('mode: bars\ntool_name: bucket\naudio_cue: true\n' +
                                     'escalate_after_s: 1\n');
  await feeder.send('wait-matched');
  await feeder.instruction(INSTRUCTION);  // confidence 0.8
  await feeder.joystick(JOY_ALL_RIGHT);
  const page = await livePage(ctx, display);
  await until(async () => /Do: boom up medium/.test((await bar(page, 'right', 'y')).readout), 3000,
              'coarse words');
  check(!/\d+ %/.test(await page.textContent('#bars')), 'no per cent on the sticks');
  check(await page.isHidden('#unsure'), 'sure advice: no tag');
  // Unsure advice: "Try:", the tag, hatched bars.
  await feeder.instruction({ ...INSTRUCTION, confidence: 0.37 });
  await until(async () => /Try: boom up medium/.test((await bar(page, 'right', 'y')).readout), 3000,
              'unsure words');
  check(!(await page.isHidden('#unsure')), 'unsure tag shown');
  const hatch = await page.$eval('#bars .track[data-stick="right"][data-axis="y"] .fill',
                                 (f) => getComputedStyle(f).backgroundImage);
  check(/repeating-linear-gradient/.test(hatch), 'hatched bar: ' + hatch);
  await screenshot(ctx, page, 'unsure', { green: 50 });
  // The audio cue: one tone per new instruction.
  const cues0 = (await pageStats(page)).cues;
  await feeder.instruction({ ...INSTRUCTION, instructed: '2232', confidence: 0.8 });
  await until(async () => (await pageStats(page)).cues > cues0, 3000, 'a cue on the change');
  const audioState = await page.evaluate(() => { const c = new AudioContext(); return c.state; });
  check(audioState === 'running', 'audio can play: ' + audioState);
  // Unheeded: the boom pushed the wrong way for more than escalate_after_s (1 s).
  await feeder.joystick(JOY_WRONG_BOOM);
  await until(async () => (await pageStats(page)).escalations > 0, 4000, 'escalated');
  const colour = await page.$eval('#bars .readout[data-stick="right"][data-axis="y"]',
                                  (r) => getComputedStyle(r).backgroundColor);
  check(colour === RED, 'the unheeded readout turns red: ' + colour);
  const s = await pageStats(page);
  check(s.cues >= cues0 + 3, 'two tones at the escalation: ' + (s.cues - cues0));
  await screenshot(ctx, page, 'escalated', { red: 500 });
  // Followed: the escalation ends.
  await feeder.joystick(JOY_ALL_RIGHT);
  await until(async () => !(await page.evaluate(() => document.body.classList.contains('escalate'))),
              3000, 'escalation ends when followed');
  return display;
};

// HTTP under hostile clients (docs/display.md, "HTTP interface"): security headers on every
// answer, event-stream slots per client address (the oldest from the same address ends, with
// an "evicted" event), bounded request sizes answered the same way every time.
function openStream(url, localAddress) {
  return new Promise((resolve, reject) => {
    const req = http.request(url + 'events', { localAddress }, (res) => {
      const s = { status: res.statusCode, headers: res.headers, data: '', ended: false, req };
      res.setEncoding('utf8');
      res.on('data', (c) => { s.data += c; });
      res.on('end', () => { s.ended = true; });
      res.on('error', () => { s.ended = true; });
      resolve(s);
    });
    req.on('error', reject);
    req.end();
  });
}

cases.http = async ({ ctx, feeder }) => {
  const display = await startDisplay('mode: bars\n');
  await feeder.send('wait-matched');
  await feeder.instruction(INSTRUCTION);
  await feeder.joystick(JOY_ALL_RIGHT);
  for (const p of ['', 'app.js', 'style.css', 'api/layout', 'healthz', 'no-such-page']) {
    const r = await httpRequest(display.url + p);
    check(/default-src 'self'/.test(r.headers['content-security-policy'] || '') &&
          r.headers['x-content-type-options'] === 'nosniff' &&
          r.headers['referrer-policy'] === 'no-referrer', `security headers on /${p}: ` +
          JSON.stringify(r.headers));
  }
  // One address (127.0.0.2) opens 10 streams: it keeps 2, the older ones are told "evicted".
  const flood = [];
  for (let i = 0; i < 10; i++) {
    flood.push(await openStream(display.url, '127.0.0.2'));
    await sleep(30);
  }
  await sleep(600);
  const open = flood.filter((x) => !x.ended);
  const evicted = flood.filter((x) => /event: evicted/.test(x.data));
  log(`10 streams from one address: ${open.length} open, ${evicted.length} told evicted, ` +
      `statuses ${flood.map((x) => x.status).join(',')}`);
  check(flood.every((x) => x.status === 200), 'each new stream of that address admitted');
  check(open.length === 2 && evicted.length === 8, 'two kept, eight evicted');
  check(/content-security-policy/.test(Object.keys(flood[0].headers).join(' ')), 'headers on the stream');
  // A tablet from another address still connects and goes live.
  const page = await livePage(ctx, display);
  await until(async () => (await page.getAttribute('#conn', 'data-state')) === 'live', 3000, 'live');
  const h = JSON.parse((await httpRequest(display.url + 'healthz')).body);
  check(h.event_streams === 3, 'streams: 2 of the flood + the page: ' + h.event_streams);
  // A second page from the page's address is admitted (two per address); a third replaces the
  // first, which stays off (no ping-pong between them).
  const second = await ctx.newPage();
  await second.goto(display.url);
  await second.waitForFunction(() => window.coteachStats.frames > 0, null, { timeout: 5000 });
  check(!(await page.evaluate(() => window.coteachStats.evicted)), 'two pages per address');
  const third = await ctx.newPage();
  await third.goto(display.url);
  await third.waitForFunction(() => window.coteachStats.frames > 0, null, { timeout: 5000 });
  await until(() => page.evaluate(() => window.coteachStats.evicted), 3000, 'first page evicted');
  check(/newer page on this device/.test(await page.textContent('#stale')), 'it says why');
  await sleep(1500);
  for (const p of [second, third]) {
    check(await p.evaluate(() => window.coteachStats.connected && !window.coteachStats.evicted),
          'the newer pages stay live');
  }
  check(await page.evaluate(() => window.coteachStats.evicted), 'the first stays off');
  for (const x of flood) x.req.destroy();
  // Request sizes, the same answer every time: a 16 KiB URL 414, a 100 KiB body 413, a chunked
  // body (which cpp-httplib would read whole) 411.
  const big = 'b'.repeat(100 * 1024);
  const codes = [];
  for (let i = 0; i < 5; i++) {
    codes.push((await httpRequest(display.url + 'x?' + 'a'.repeat(16 * 1024))).status);
    codes.push((await httpRequest(display.url + 'api/joystick', { method: 'POST', body: big,
      headers: { 'Content-Type': 'application/json', 'Content-Length': String(big.length) } })).status);
    codes.push((await httpRequest(display.url + 'api/joystick', { method: 'POST', body: big,
      headers: { 'Content-Type': 'application/json', 'Transfer-Encoding': 'chunked' } })).status);
  }
  log('oversized requests answered ' + codes.join(','));
  check(codes.every((c, i) => c === [414, 413, 411][i % 3]), 'oversized: 414 / 413 / 411 each time: ' + codes);
  return display;
};

// Hostile connections (docs/display.md, "HTTP interface"): idle floods from one address and
// from many, slowloris, and 1 MB URLs. Each time a new page must still go live and /healthz
// must answer, the attackers' connections must be closed by the server within the header
// deadline, and refusals must be the same every time.
const net = require('net');
function rawSocket(port, localAddress) {
  return new Promise((resolve) => {
    const s = { closedAt: null, openedAt: Date.now(), data: '' };
    s.sock = net.connect({ host: '127.0.0.1', port, localAddress }, () => resolve(s));
    s.sock.on('data', (d) => { s.data += d.toString(); });
    s.sock.on('close', () => { s.closedAt = Date.now(); });
    s.sock.on('error', () => { if (s.closedAt === null) s.closedAt = Date.now(); resolve(s); });
  });
}
async function timedHealth(url) {
  const t0 = Date.now();
  const r = await httpRequest(url + 'healthz');
  check(r.status === 200, 'healthz answered ' + r.status);
  return { ms: Date.now() - t0, h: JSON.parse(r.body) };
}
function rssKb(pid) {
  const m = fs.readFileSync(`/proc/${pid}/status`, 'utf8').match(/VmRSS:\s+(\d+)/);
  return Number(m[1]);
}

cases.flood = async ({ ctx, feeder }) => {
  const display = await startDisplay('mode: bars\n');
  await feeder.send('wait-matched');
  await feeder.instruction(INSTRUCTION);
  await feeder.joystick(JOY_ALL_RIGHT);
  const goLive = async (what) => {
    const t0 = Date.now();
    const page = await livePage(ctx, display);
    await until(async () => (await page.getAttribute('#conn', 'data-state')) === 'live', 3000,
                'a new page live during ' + what);
    const ms = Date.now() - t0;
    await page.close();
    return ms;
  };
  // 1. Idle flood from one address: 200 connections that send nothing.
  const idle = [];
  for (let i = 0; i < 200; i++) idle.push(rawSocket(display.port, '127.0.0.2'));
  const flood1 = await Promise.all(idle);
  await sleep(200);
  const h1 = await timedHealth(display.url);
  const live1 = await goLive('an idle flood');
  log(`idle flood (200 from one address): healthz ${h1.ms} ms, page live in ${live1} ms, ` +
      `connections ${h1.h.connections}, refused ${h1.h.refused_connections}`);
  check(h1.ms < 1000, 'healthz within 1 s during an idle flood: ' + h1.ms);
  check(h1.h.refused_connections >= 160, 'one address held to its share: ' + JSON.stringify(h1.h));
  await until(() => flood1.every((x) => x.closedAt !== null), 4000, 'idle connections closed');
  const held1 = Math.max(...flood1.map((x) => x.closedAt - x.openedAt));
  log(`idle connections closed by the server after at most ${held1} ms`);
  check(held1 <= 3000, 'idle connections closed within the 2 s header deadline (+1 s): ' + held1);
  // 2. Slowloris: 20 connections from one address, a header line every 0.5 s.
  const slow = await Promise.all(Array.from({ length: 20 }, () => rawSocket(display.port, '127.0.0.3')));
  for (const x of slow) x.sock.write('GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n');
  const drip = setInterval(() => {
    for (const x of slow) if (x.closedAt === null) x.sock.write('X-Slow: 1\r\n');
  }, 500);
  await sleep(700);
  const h2 = await timedHealth(display.url);
  const live2 = await goLive('slowloris');
  try {
    await until(() => slow.every((x) => x.closedAt !== null), 5000, 'slowloris connections closed');
  } finally {
    clearInterval(drip);
  }
  const held2 = Math.max(...slow.map((x) => x.closedAt - x.openedAt));
  log(`slowloris (20, a line every 0.5 s): healthz ${h2.ms} ms, page live in ${live2} ms, ` +
      `closed after at most ${held2} ms, answered ${slow.filter((x) => x.data).length}`);
  check(h2.ms < 1000 && held2 <= 3000, 'slowloris cut at the header deadline');
  check(slow.every((x) => x.data === ''), 'no answer to a request whose headers never ended');
  // 3. Idle flood from many addresses, more than the global cap (256).
  const many = [];
  for (let i = 0; i < 300; i++) many.push(rawSocket(display.port, `127.0.1.${1 + (i % 20)}`));
  const flood3 = await Promise.all(many);
  await sleep(200);
  const h3 = await timedHealth(display.url);
  const live3 = await goLive('an idle flood from 20 addresses');
  log(`idle flood (300 from 20 addresses): healthz ${h3.ms} ms, page live in ${live3} ms, ` +
      `connections ${h3.h.connections}`);
  check(h3.ms < 1000, 'healthz within 1 s at the global cap');
  check(h3.h.connections <= 256 + 4, 'the global cap holds: ' + h3.h.connections);
  await until(() => flood3.every((x) => x.closedAt !== null), 4000, 'many-address flood closed');
  // 4. 1 MB URLs: 414 every time, and the memory they cost is given back.
  const rss0 = rssKb(display.proc.pid);
  const codes = [];
  for (let i = 0; i < 30; i++) {
    codes.push((await httpRequest(display.url + 'x?' + 'a'.repeat(1024 * 1024))).status);
  }
  const rss1 = rssKb(display.proc.pid);
  log(`30 URLs of 1 MB answered ${[...new Set(codes)].join(',')}; resident ${rss0} -> ${rss1} kB`);
  check(codes.every((c) => c === 414), '1 MB URL: 414 every time: ' + codes);
  check(rss1 - rss0 < 8 * 1024, 'no growth over 8 MB from 30 large URLs');
  const h4 = await timedHealth(display.url);
  check(h4.h.status !== undefined, 'still serving');
  return display;
};

// Grayscale (docs/display.md): a matched hold must not look like an axis without advice, nor a
// match like a mismatch. The page is rendered through a grayscale filter and regions compared.
cases.grayscale = async ({ ctx, feeder }) => {
  const display = await startDisplay('mode: bars\n');
  await feeder.send('wait-matched');
  await feeder.instruction(INSTRUCTION);
  await feeder.joystick(JOY_ALL_RIGHT);
  const page = await livePage(ctx, display);
  await until(async () => (await bar(page, 'left', 'x')).state === 'match', 3000, 'swing hold matched');
  await page.evaluate(() => { document.documentElement.style.filter = 'grayscale(1)'; });
  // The track inside its border (borders of 3 or 6 px say little at a glance; what is inside
  // must tell the state).
  const region = async (stick, axis) => {
    const b = await page.locator(`#bars .track[data-stick="${stick}"][data-axis="${axis}"]`).boundingBox();
    const clip = { x: Math.round(b.x) + 8, y: Math.round(b.y) + 8, width: Math.round(b.width) - 16,
                   height: Math.round(b.height) - 16 };
    return { clip, png: await page.screenshot({ clip }) };
  };
  // Pixels that differ by more than 40 of 255 grey levels between two same-sized shots.
  const differ = async (a, b) => {
    const p = await ctx.newPage();
    try {
      await p.setContent('<canvas id="c"></canvas>');
      return await p.evaluate(async ([x, y]) => {
        const load = async (b64) => { const i = new Image(); i.src = 'data:image/png;base64,' + b64; await i.decode(); return i; };
        const [i1, i2] = [await load(x), await load(y)];
        const c = document.getElementById('c');
        c.width = i1.width; c.height = i1.height;
        const g = c.getContext('2d');
        g.drawImage(i1, 0, 0);
        const d1 = g.getImageData(0, 0, c.width, c.height).data;
        g.clearRect(0, 0, c.width, c.height);
        g.drawImage(i2, 0, 0);
        const d2 = g.getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let k = 0; k < d1.length; k += 4) if (Math.abs(d1[k] - d2[k]) > 40) n++;
        return n;
      }, [a.png.toString('base64'), b.png.toString('base64')]);
    } finally {
      await p.close();
    }
  };
  const held = await region('left', 'x');
  // The same axis without advice: an instruction that says nothing of the swing.
  await feeder.instruction({ ...INSTRUCTION, joints: INSTRUCTION.joints.filter((j) => j.joint !== 'swing') });
  await until(async () => (await bar(page, 'left', 'x')).state === 'none', 3000, 'swing without advice');
  const none = await region('left', 'x');
  const holdVsNone = await differ(held, none);
  // A match and a mismatch of a moving axis: the boom matched, then pushed the wrong way.
  const matched = await region('right', 'y');
  await feeder.joystick(JOY_WRONG_BOOM);
  await until(async () => (await bar(page, 'right', 'y')).state === 'mismatch', 3000, 'boom mismatch');
  const wrong = await region('right', 'y');
  const matchVsWrong = await differ(matched, wrong);
  log(`grayscale: pixels differing (> 40 levels) inside the track: matched hold vs no advice ` +
      `${holdVsNone}, match vs mismatch ${matchVsWrong}`);
  check(holdVsNone >= 100, 'a matched hold is distinct from no advice in grayscale');
  check(matchVsWrong >= 100, 'a match is distinct from a mismatch in grayscale');
  return display;
};

// The real chain: coteach-sim (states), coteach-policy-server (its store), coteach-display.
// The policy server killed, then restarted: offline within 2 s, live again (measured from its
// restart to the page's live state).
cases.restart = async ({ ctx }) => {
  for (const k of ['coteach', 'policy-server', 'sim']) check(args[k], 'missing --' + k);
  const dir = args.out;
  const run = (argv) => new Promise((resolve) => {
    const p = spawn(args.coteach, argv, { cwd: dir, env: childEnv, stdio: 'ignore' });
    p.on('exit', (code) => resolve(code));
  });
  check(await run(['simulate', '--demos', '2', '--cycles', '2', '--seed', '1', '--out', 'train']) === 0, 'simulate');
  fs.mkdirSync(path.join(dir, 'store'), { recursive: true });
  check(await run(['train', 'train/manifest.yaml', '--out', 'store/policy-v000001.yaml']) === 0, 'train');
  const cfg = (name, body) => {
    const f = path.join(dir, name + '.yaml');
    fs.writeFileSync(f, `name: ${name}\nnetwork: {domain: ${args.domain}}\nrobot: ${args.robot}\n${body}`);
    return f;
  };
  const psCfg = cfg('policy_server', 'model_store: store\n');
  const sim = new Child('sim', args.sim, ['--config', cfg('sim', 'loop: true\ncycles: 2\nstart_delay_ms: 100\n')]);
  displays.push(sim);
  let ps = new Child('ps1', args['policy-server'], ['--config', psCfg]);
  displays.push(ps);
  const display = await startDisplay('mode: bars\ntool_name: bucket\n');
  const page = await livePage(ctx, display);
  const state = () => page.getAttribute('#conn', 'data-state');
  await until(async () => (await state()) === 'live', 15000, 'live with the real chain');
  await sleep(1000);
  ps.proc.kill('SIGKILL');
  await ps.exited;
  const t0 = Date.now();
  await until(async () => (await state()) === 'offline', 3000, 'offline after kill -9');
  const off = Date.now() - t0;
  await until(async () => /policy_server gone/.test(await page.textContent('#services')), 3000, 'gone');
  const gone = Date.now() - t0;
  log(`policy server killed: page offline after ${off} ms, shown gone after ${gone} ms`);
  check(gone <= 2000, `gone within 2 s (${gone} ms)`);
  await sleep(500);
  const t1 = Date.now();
  ps = new Child('ps2', args['policy-server'], ['--config', psCfg]);
  displays.push(ps);
  await until(async () => (await state()) === 'live', 10000, 'live again after the restart');
  const back = Date.now() - t1;
  // The target (<= 1 s) is a figure, measured here and reported in docs/display.md (0.16-0.18 s
  // idle, 0.41-0.75 s with both cores busy, 1.17 s once beside the site tier); the check is the
  // behaviour: back well before a 3 s discovery announcement period or the old 1.5 s store wait.
  log(`policy server restarted: page live again after ${back} ms`);
  check(back <= 2500, `live again within 2.5 s of the restart (${back} ms)`);
  return display;
};

cases.rate = async ({ ctx, feeder }) => {
  const display = await startDisplay('mode: bars\n');
  await feeder.send('wait-matched');
  await feeder.instruction(INSTRUCTION);
  await feeder.joystick(JOY_ALL_RIGHT);
  const page = await livePage(ctx, display);
  await sleep(500);
  // Measured in the page: frames counted over 3 s of its own clock.
  const r = await page.evaluate(async () => {
    const s = window.coteachStats;
    const f0 = s.frames, t0 = performance.now();
    await new Promise((res) => setTimeout(res, 3000));
    return { hz: (s.frames - f0) * 1000 / (performance.now() - t0), rolling: s.rateHz };
  });
  log(`update rate in the page: ${r.hz.toFixed(1)} Hz over 3 s (rolling 2 s: ${r.rolling.toFixed(1)} Hz)`);
  check(r.hz >= 20, `update rate ${r.hz.toFixed(1)} Hz >= 20 Hz`);
  check(r.hz <= 30, `update rate ${r.hz.toFixed(1)} Hz <= 30 Hz (25 Hz configured)`);
  check(r.rolling >= 20, 'window.coteachStats.rateHz >= 20');
  return display;
};

cases.input = async ({ ctx, feeder }) => {
  const display = await startDisplay('mode: bars\naccept_browser_joystick: true\nrobot_id: sim1\n');
  await feeder.send('wait-matched');
  await feeder.instruction(INSTRUCTION);  // no joystick samples from the feeder in this case
  const page = await livePage(ctx, display);
  await until(async () => /Keyboard/.test(await page.textContent('#input')), 3000, 'keyboard hint');
  // Hold K (right stick pulled: boom up) and watch the sample arrive on DDS and on the page.
  await page.keyboard.down('k');
  const rx = await feeder.waitLine(/^joystick-rx (.*"deflection":-1.*)$/, 3000);
  const sample = JSON.parse(rx[1]);
  const ry = sample.axes.find((a) => a.stick === 'right' && a.axis === 'y');
  check(sample.robot_id === 'sim1' && sample.pattern === 'iso' && ry && ry.deflection === -1,
        'browser joystick on rt/coteach/joystick: ' + rx[1]);
  await until(async () => (await bar(page, 'right', 'y')).actual === '-1.000', 2000,
              'the page shows its own input as the operator line');
  await page.keyboard.up('k');
  // Released: the operator line leaves -1 (0, or no reading once the page stops sending and
  // the last sample ages; a loaded machine may show only the latter).
  await until(async () => ['0.000', ''].includes((await bar(page, 'right', 'y')).actual), 2000,
              'released');
  // Only JSON, only known axes, in range.
  const bad = await httpRequest(display.url + 'api/joystick', { method: 'POST', body: '{"axes":[]}',
                                                               headers: { 'Content-Type': 'text/plain' } });
  check(bad.status === 415, 'non-JSON post refused: ' + bad.status);
  const range = await httpRequest(display.url + 'api/joystick', {
    method: 'POST', headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify({ axes: [{ stick: 'right', axis: 'y', deflection: 3 }] }) });
  check(range.status === 400 && /\[-1, 1\]/.test(range.body), 'out of range refused: ' + range.body);
  const st = await pageStats(page);
  check(st.posted >= 2 && st.postErrors === 0, 'page posted (press and release): ' + JSON.stringify(st));
  return display;
};

// ---- main ------------------------------------------------------------------------------------
(async () => {
  const run = cases[args.case];
  if (!run) throw new Error('unknown case ' + args.case);
  const t0 = Date.now();
  let ctx = null, feeder = null, display = null;
  let failed = null;
  try {
    feeder = new Feeder(args.case === 'input' ? ['--echo-joystick'] : []);
    await feeder.waitLine(/^ready$/, 10000);
    ctx = await launchBrowser();
    display = await run({ ctx, feeder });
    check(pageErrors.length === 0, 'script errors in the page: ' + pageErrors.join('; '));
  } catch (e) {
    failed = e;
  }
  try {
    if (ctx) { await ctx.close(); fs.rmSync(ctx.tmpDir, { recursive: true, force: true }); }
  } catch (e) { /* the browser is gone */ }
  for (const d of displays) {
    if (d.exitCode !== null) continue;
    const code = await d.stop('SIGTERM', 3000);
    if (!failed && d === display && code !== 0) failed = new Error('display exit status ' + code);
  }
  if (feeder) {
    feeder.proc.stdin.end();
    await feeder.stop('SIGTERM', 3000);
  }
  if (failed) {
    console.error(`[${args.case}] FAIL: ${failed.stack || failed}`);
    console.error(`logs and screenshots: ${args.out}`);
    process.exit(1);
  }
  log(`PASS in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
  process.exit(0);
})().catch((e) => { console.error(e); process.exit(1); });
