// coteach operator display. Plain JavaScript, no dependencies. The display service pushes one
// frame per update (Server-Sent Events, /events); this page only draws it. Modes: bars
// (direction and magnitude per stick axis), circles (one per stick: right or not), none (control
// group: no guidance, connection state only). URL: ?mode=bars|circles|none, ?buttons=0 hides the
// mode switch, ?input=off never sends browser joystick input.
'use strict';
(function () {
  const MODES = ['bars', 'circles', 'none'];
  const params = new URLSearchParams(window.location.search);
  const $ = (id) => document.getElementById(id);
  const ARM = 42;        // [% of the track] from the knob's edge to the end, per side
  const KNOB_EDGE = 58;  // [%] 50 % + half the knob

  // Measurements for tests and for the curious: window.coteachStats.
  const stats = window.coteachStats = {
    frames: 0, opened: 0, errors: 0, connected: false, rateHz: 0, lastSeq: 0, mode: null,
    lastFrameAt: 0, posted: 0, postErrors: 0, layoutLoads: 0, announcements: 0,
    connection: null, fitted: null, escalations: 0, cues: 0, cueErrors: 0, evicted: false,
  };
  const arrivals = [];  // performance.now() of frames in the last 2 s

  let layout = null;
  let layoutText = '';
  let mode = null;
  let frame = null;
  let source = null;
  let els = { axes: [], sticks: [] };

  function text(el, s) { if (el.textContent !== s) el.textContent = s; }
  function make(tag, cls, parent, content) {
    const e = document.createElement(tag);
    if (cls) e.className = cls;
    if (content !== undefined) e.textContent = content;
    if (parent) parent.appendChild(e);
    return e;
  }
  function cap(s) { return s ? s.charAt(0).toUpperCase() + s.slice(1) : s; }

  // ---- mode -------------------------------------------------------------------------------
  function setMode(m, updateUrl) {
    if (!MODES.includes(m)) m = 'bars';
    mode = m;
    stats.mode = m;
    document.body.dataset.mode = m;
    for (const b of document.querySelectorAll('#modes button')) {
      b.setAttribute('aria-pressed', String(b.dataset.mode === m));
    }
    if (updateUrl) {
      const p = new URLSearchParams(window.location.search);
      p.set('mode', m);
      window.history.replaceState(null, '', '?' + p.toString());
    }
    fit();
    render();
  }
  for (const b of document.querySelectorAll('#modes button')) {
    b.addEventListener('click', () => setMode(b.dataset.mode, true));
  }
  if (params.get('buttons') === '0') document.body.classList.add('no-buttons');
  // Keys 1, 2, 3 choose the mode (unless the switch is hidden).
  window.addEventListener('keydown', (e) => {
    if (e.altKey || e.ctrlKey || e.metaKey || document.body.classList.contains('no-buttons')) return;
    const i = ['Digit1', 'Digit2', 'Digit3'].indexOf(e.code);
    if (i >= 0) { setMode(MODES[i], true); e.preventDefault(); }
  });

  // ---- layout: one cross per stick, one row per joint on no stick --------------------------
  function build() {
    const bars = $('bars');
    const circles = $('circles');
    bars.replaceChildren();
    circles.replaceChildren();
    els = { axes: layout.axes.map(() => null), sticks: [] };
    layout.sticks.forEach((stick, si) => {
      const sec = make('section', 'stick', bars);
      sec.dataset.stick = stick.name;
      make('h2', '', sec, stick.name.toUpperCase() + ' STICK');
      const cross = make('div', 'cross', sec);
      const top = make('div', 'end top', cross);
      const pad = make('div', 'pad', cross);
      const bottom = make('div', 'end bottom', cross);
      const readouts = make('div', 'readouts', sec);
      for (const ai of stick.axes) {
        const a = layout.axes[ai];
        const track = make('div', 'track ' + (a.axis === 'y' ? 'y' : 'x'), pad);
        track.dataset.stick = a.stick;
        track.dataset.axis = a.axis;
        track.dataset.joint = a.joint;
        const fill = make('div', 'fill', track);
        const op = make('div', 'op', track);
        if (a.axis === 'y') {
          text(top, a.positive_words);
          text(bottom, a.negative_words);
        } else {
          make('div', 'end right', pad, a.positive_words);
          make('div', 'end left', pad, a.negative_words);
        }
        const r = make('div', 'readout', readouts);
        r.dataset.stick = a.stick;
        r.dataset.axis = a.axis;
        els.axes[ai] = { a, track, fill, op, readout: r, vertical: a.axis === 'y', section: sec };
      }
      make('div', 'knob', pad);

      const box = make('div', 'circle-box', circles);
      const c = make('div', 'circle', box);
      c.dataset.stick = stick.name;
      const glyph = make('span', 'glyph', c, '–');
      const word = make('span', 'word', c, '');
      make('h2', '', box, stick.name.toUpperCase() + ' STICK');
      els.sticks[si] = { circle: c, glyph, word };
    });
    const others = layout.axes.map((a, i) => [a, i]).filter(([a]) => !a.stick);
    if (others.length) {
      const sec = make('section', 'stick other', bars);
      make('h2', '', sec, 'OTHER CONTROLS');
      const readouts = make('div', 'readouts');
      for (const [a, ai] of others) {
        const row = make('div', 'other-row', sec);
        make('div', 'end', row, a.negative_words);
        const track = make('div', 'track other', row);
        track.dataset.joint = a.joint;
        const fill = make('div', 'fill', track);
        const op = make('div', 'op', track);
        make('div', 'knob', track);
        make('div', 'end', row, a.positive_words);
        const r = make('div', 'readout', readouts);
        els.axes[ai] = { a, track, fill, op, readout: r, vertical: false };
      }
      sec.appendChild(readouts);
    }
  }

  async function loadLayout() {
    const r = await fetch('api/layout', { cache: 'no-store' });
    if (!r.ok) throw new Error('layout: HTTP ' + r.status);
    const t = await r.text();
    stats.layoutLoads++;
    if (t === layoutText) return;
    layoutText = t;
    layout = JSON.parse(t);
    build();
    if (mode === null) setMode(params.get('mode') || layout.mode, false);
    else fit();
    setupInput();
  }


  // ---- fitting the window: every stick and what it says, without scrolling ----------------
  // The crosses (bars) or circles are sized so that all sticks stand side by side inside the
  // window, with each readout's height reserved for its longest text, so a new instruction
  // never moves anything. Runs when the layout, the mode or the window size changes.
  const CROSS = [110, 420];
  const CIRCLE = [90, 300];
  function px(name, v) { document.documentElement.style.setProperty(name, Math.round(v) + 'px'); }
  function longest(a) {
    const w = a.positive_words.length >= a.negative_words.length ? a.positive_words : a.negative_words;
    return ['Do: ' + w + ' 100 % — you: ' + w + ' 100 %', '✗ ADJUST'];
  }
  function reserveReadouts() {
    for (const e of els.axes) {
      if (!e) continue;
      const keep = Array.from(e.readout.childNodes);
      e.readout.style.minHeight = '';
      const [line, mark] = longest(e.a);
      e.readout.replaceChildren();
      make('span', 'text', e.readout, line);
      make('span', 'mark', e.readout, mark);
      e.readout.style.minHeight = Math.ceil(e.readout.getBoundingClientRect().height) + 'px';
      e.readout.replaceChildren(...keep);
    }
  }
  // The plan line's height, reserved for a long "until ... then ..." (tool and object names as
  // the robot's, object names up to 12 letters).
  function reservePlan() {
    const plan = $('plan');
    const keep = [$('until').textContent, $('then').textContent, plan.hidden, $('progress').hidden,
                  $('unsure').hidden];
    plan.style.minHeight = '';
    plan.hidden = false;
    $('progress').hidden = false;
    $('unsure').hidden = false;
    const words = layout.axes.map((a) => longest(a)[0].split(' — ')[0].slice(4).replace(' 100 %', ''));
    words.sort((x, y) => y.length - x.length);
    text($('until'), 'Until the ' + (layout.tool_name || 'tool') + ' is at the ' + 'x'.repeat(12) +
                     ' target — 0.00 m to go');
    text($('then'), 'then: ' + words.slice(0, 2).join(', '));
    plan.style.minHeight = Math.ceil(plan.getBoundingClientRect().height) + 'px';
    text($('until'), keep[0]);
    text($('then'), keep[1]);
    plan.hidden = keep[2];
    $('progress').hidden = keep[3];
    $('unsure').hidden = keep[4];
  }

  function fit() {
    if (!layout || mode === null || mode === 'none') return;
    // Phones are held at about half a tablet's distance: the same angle takes 0.7 of the size.
    const textPx = (layout.text_px || 29) * (window.innerWidth < 600 ? 0.7 : 1);
    document.documentElement.style.setProperty('--text', textPx + 'px');
    const main = $('guidance');
    const ms = getComputedStyle(main);
    const width = main.clientWidth - parseFloat(ms.paddingLeft) - parseFloat(ms.paddingRight);
    const plan = $('plan');
    reservePlan();
    const planH = getComputedStyle(plan).display === 'none' ? 0 : plan.offsetHeight + 6;
    const height = window.innerHeight - $('header').offsetHeight - $('footer').offsetHeight -
                   parseFloat(ms.paddingTop) - parseFloat(ms.paddingBottom) - planH - 6;
    const circles = mode === 'circles';
    const view = $(circles ? 'circles' : 'bars');
    const blocks = Array.from(view.children).filter((b) => !b.classList.contains('other'));
    const n = Math.max(1, blocks.length);
    const gap = parseFloat(getComputedStyle(view).columnGap) || 0;
    const col = Math.floor((width - gap * (n - 1)) / n);
    px('--col', col);
    const [lo, hi] = circles ? CIRCLE : CROSS;
    const name = circles ? '--circle' : '--cross';
    let size = Math.min(hi, col);
    for (let i = 0; i < 2; i++) {  // the labels' size follows the cross: settle in two passes
      px(name, size);
      if (!circles) reserveReadouts();
      const extra = Math.max(...blocks.map((b) => b.offsetHeight)) - size;
      size = Math.max(lo, Math.min(hi, col, height - extra));
    }
    px(name, size);
    if (!circles) reserveReadouts();
    stats.fitted = { mode, size: Math.round(size), col, width, height, text: textPx };
  }
  window.addEventListener('resize', () => fit());


  // ---- audio cue (optional: configuration audio_cue, or ?audio=1 / ?audio=0) -------------
  // A short tone when the advice changes, two when unheeded advice is escalated. Browsers start
  // sound only after a user gesture unless allowed; the page tries at once and again on the first
  // key or touch.
  let audio = null;
  let lastInstructed = null;
  function audioOn() {
    const p = params.get('audio');
    return p === '1' || (p !== '0' && layout && layout.audio_cue);
  }
  function cue(n) {
    if (!audioOn()) return;
    try {
      audio = audio || new AudioContext();
      if (audio.state === 'suspended') audio.resume();
      for (let i = 0; i < n; i++) {
        const o = audio.createOscillator();
        const g = audio.createGain();
        o.frequency.value = 880;
        g.gain.value = 0.2;
        o.connect(g).connect(audio.destination);
        const t = audio.currentTime + i * 0.18;
        o.start(t);
        o.stop(t + 0.09);
      }
      stats.cues += n;
    } catch (e) {
      stats.cueErrors++;
    }
  }
  for (const ev of ['keydown', 'pointerdown']) {
    window.addEventListener(ev, () => { if (audio && audio.state === 'suspended') audio.resume(); });
  }

  // ---- drawing --------------------------------------------------------------------------
  function place(el, vertical, v) {
    // Fill from the knob's edge towards the end of the deflection's side.
    const len = Math.min(1, Math.abs(v)) * ARM + '%';
    el.style.top = el.style.bottom = el.style.left = el.style.right = '';
    if (vertical) {
      el.style.height = len;
      if (v > 0) el.style.bottom = KNOB_EDGE + '%'; else el.style.top = KNOB_EDGE + '%';
    } else {
      el.style.width = len;
      if (v > 0) el.style.left = KNOB_EDGE + '%'; else el.style.right = KNOB_EDGE + '%';
    }
  }
  function placeLine(el, vertical, v) {
    const d = Math.min(1, Math.abs(v));
    const pos = v > 0 ? KNOB_EDGE + d * ARM : v < 0 ? 100 - KNOB_EDGE - d * ARM : 50;
    el.style.top = el.style.bottom = el.style.left = el.style.right = '';
    if (vertical) el.style.bottom = pos + '%'; else el.style.left = pos + '%';
  }
  function arrow(vertical, v) { return vertical ? (v > 0 ? '▲' : '▼') : (v > 0 ? '▶' : '◀'); }

  let unsure = false;  // the advice drawn is one the policy is unsure of
  function drawAxis(e, view, advice, dead) {
    const desired = advice ? view.desired : null;
    const actual = view.actual;
    const has = desired !== null && desired !== undefined;
    const moving = has && Math.abs(desired) > dead;
    const state = !has ? 'none' : actual === null ? 'unknown' : view.matched ? 'match' : 'mismatch';
    e.track.dataset.desired = has ? desired.toFixed(3) : '';
    e.track.dataset.actual = actual === null ? '' : actual.toFixed(3);
    e.track.dataset.state = state;
    e.track.classList.toggle('hold', has && !moving);
    e.track.classList.toggle('match', state === 'match');
    e.track.classList.toggle('mismatch', state === 'mismatch');
    e.fill.classList.toggle('on', moving);
    e.fill.classList.toggle('match', moving && view.matched);
    if (moving) {
      place(e.fill, e.vertical, desired);
      text(e.fill, view.matched ? '✓' : arrow(e.vertical, desired));
    }
    e.op.classList.toggle('on', actual !== null);
    if (actual !== null) placeLine(e.op, e.vertical, actual);
    e.readout.className = 'readout ' + state;
    const mark = state === 'match' ? '✓ MATCHED' : state === 'mismatch' ? '✗ ADJUST' :
                 state === 'unknown' ? '? NO JOYSTICK' : '';
    const line = (has ? (unsure ? 'Try: ' : 'Do: ') + view.desired_text : 'No advice') +
                 (actual !== null ? ' — you: ' + view.actual_text : '');
    if (e.readout.dataset.line !== line + mark) {
      e.readout.dataset.line = line + mark;
      e.readout.replaceChildren();
      make('span', 'text', e.readout, line);
      make('span', 'mark', e.readout, mark);
    }
  }

  const STICK_WORDS = {
    match: ['✓', 'GOOD'], mismatch: ['✗', 'CHANGE'], unknown: ['?', 'NO JOYSTICK'], none: ['–', ''],
  };

  // "Until the bucket is at the truck target — 0.12 m to go", a progress bar, "then: …".
  function drawPlan(f) {
    const shown = f !== null && f.target !== null && f.target !== undefined && !!f.until_text;
    $('plan').hidden = !shown;
    text($('until'), shown ? cap(f.until_text) : '');
    text($('then'), shown ? f.next_text || '' : '');
    const bar = $('progress');
    const p = shown && typeof f.progress === 'number' ? Math.min(1, Math.max(0, f.progress)) : null;
    bar.hidden = p === null;
    const pct = p === null ? 0 : Math.round(p * 100);
    if (bar.getAttribute('aria-valuenow') !== String(pct)) {
      bar.setAttribute('aria-valuenow', String(pct));
      bar.setAttribute('aria-valuetext', pct + ' % of the way');
    }
    bar.dataset.progress = p === null ? '' : p.toFixed(3);
    bar.querySelector('.progress-fill').style.width = (p === null ? 0 : p * 100) + '%';
    text(bar.querySelector('.progress-text'), pct + ' %');
  }

  function fmtAge(a) { return a === null || a === undefined ? 'never' : a.toFixed(2) + ' s'; }

  // ---- the connection state: the service derives it (frame.connection); the page adds only
  // what the service cannot know, that no frames arrive from it.
  function connection(linked) {
    if (stats.evicted) {
      return { state: 'offline', label: 'GUIDANCE OFFLINE',
               advice: 'A newer page on this device shows the guidance. Reload this one to show it here.',
               why: 'replaced by a newer page from this address' };
    }
    if (linked && frame.connection) return frame.connection;
    if (frame === null && stats.errors === 0) {
      return { state: 'connecting', label: 'CONNECTING…', advice: '', why: '' };
    }
    return { state: 'offline', label: 'GUIDANCE OFFLINE', advice: layout.offline_advice || '',
             why: 'no updates from the display service (reconnecting…)' };
  }
  // Screen readers are told a state once per change, and only once it has held for
  // ANNOUNCE_HOLD_MS: the badge and banner show a blip (a 0.2 s pause on a loaded machine) at
  // once, but a blip and its end are not spoken.
  const ANNOUNCE_HOLD_MS = 500;
  let announced = '';
  let pending = { key: '', timer: 0 };
  function announce(c) {
    const key = c.state + '|' + c.label;
    if (key === pending.key) return;
    clearTimeout(pending.timer);
    pending = { key, timer: 0 };
    if (key === announced) return;
    pending.timer = setTimeout(() => {
      announced = key;
      pending = { key: '', timer: 0 };
      stats.announcements++;
      text($('announce'), c.label + (c.advice ? '. ' + c.advice : ''));
    }, ANNOUNCE_HOLD_MS);
  }

  function render() {
    if (!layout) return;
    const f = frame;
    const linked = stats.connected && f !== null && performance.now() - stats.lastFrameAt < 1000;
    const c = connection(linked);
    stats.connection = c.state;
    const live = c.state === 'live';
    const conn = $('conn');
    conn.dataset.state = c.state;
    text(conn, (live ? '● ' : c.state === 'connecting' ? '' : '⚠ ') + c.label);
    announce(c);
    // Values that belong to live guidance only: a dash otherwise.
    text($('policy'), live && f.policy_version ? 'v' + f.policy_version : '–');
    // The phase in words ("At pile", "To truck"), learned from the plan's objects.
    const phase = live && f.target ? f.target.phase || f.target.object : '';
    text($('target'), phase ? phase[0].toUpperCase() + phase.slice(1) : '–');
    text($('robot'), f && f.robot_id ? f.robot_id : '–');

    const banner = $('stale');
    const shown = !live && c.state !== 'connecting';
    banner.hidden = !shown;
    banner.dataset.state = c.state;
    text($('stale-head'), shown ? c.advice || c.label : '');
    text($('stale-advice'), '');
    text($('stale-why'), shown && c.why ? '(' + c.why + ')' : '');
    document.body.classList.toggle('stale', !live);
    // Advice only while the state allows it (a late joystick still shows the advice).
    const advice = linked && f.guidance && (live || c.state === 'stale');

    const dead = layout.deadzone || 0;
    unsure = !!(advice && f.unsure);
    document.body.classList.toggle('unsure', unsure);
    $('unsure').hidden = !unsure;
    const escalate = !!(advice && f.escalate);
    if (escalate && !document.body.classList.contains('escalate')) {
      stats.escalations++;
      cue(2);
    }
    document.body.classList.toggle('escalate', escalate);
    if (advice && f.instructed !== lastInstructed) {
      if (lastInstructed !== null) cue(1);
      lastInstructed = f.instructed;
    }
    if (!advice) lastInstructed = null;
    els.axes.forEach((e, i) => {
      if (!e) return;
      const view = linked && f.axes[i] ? f.axes[i] : { desired: null, actual: null, matched: false };
      drawAxis(e, view, advice, dead);
    });
    for (const sec of document.querySelectorAll('#bars .stick')) sec.classList.remove('active');
    for (const e of els.axes) {
      if (e && e.section && e.fill.classList.contains('on')) e.section.classList.add('active');
    }
    drawPlan(advice ? f : null);
    els.sticks.forEach((e, i) => {
      const s = advice && f.sticks[i] ? f.sticks[i].state : 'none';
      e.circle.dataset.state = s;
      text(e.glyph, STICK_WORDS[s][0]);
      text(e.word, STICK_WORDS[s][1]);
    });

    text($('guidance-state'), 'Guidance: ' + c.label.toLowerCase());
    if (f) {
      text($('ages'), 'Instruction: ' + fmtAge(f.instruction_age) + ' · Joystick: ' +
                      fmtAge(f.joystick_age) + ' · ' + stats.rateHz.toFixed(0) + ' updates/s');
    }
    text($('services'), !linked ? 'Services: unknown (no updates from the display service)' :
         f.services.length === 0 ? 'Services: none seen' :
         'Services: ' + f.services.map((s) => s.name + ' ' +
             (s.gone ? (s.state === 'stopping' ? 'stopped' : 'gone (' + s.age.toFixed(1) + ' s)')
                     : s.state)).join(', '));
  }

  // ---- connection -----------------------------------------------------------------------

  function onFrame(ev) {
    const now = performance.now();
    frame = JSON.parse(ev.data);
    stats.frames++;
    stats.lastSeq = Number(ev.lastEventId) || stats.lastSeq;
    stats.lastFrameAt = now;
    arrivals.push(now);
    while (arrivals.length && now - arrivals[0] > 2000) arrivals.shift();
    stats.rateHz = arrivals.length > 1
        ? (arrivals.length - 1) * 1000 / (arrivals[arrivals.length - 1] - arrivals[0]) : 0;
    stats.connected = true;
    render();
  }

  const RETRY_MS = 500;
  let retryTimer = null;
  function connect() {
    if (source) source.close();
    source = new EventSource('events');
    source.onopen = () => {
      stats.opened++;
      // The service may have restarted with another robot description: reload the layout.
      loadLayout().catch(() => {});
    };
    source.onmessage = onFrame;
    // The service ended this stream for a newer page from the same address: stay off, or the
    // two would take turns evicting each other.
    source.addEventListener('evicted', () => {
      stats.evicted = true;
      stats.connected = false;
      source.close();
      clearTimeout(retryTimer);
      render();
    });
    source.onerror = () => {
      if (stats.evicted) return;
      stats.errors++;
      stats.connected = false;
      render();
      // Reconnect every 0.5 s ourselves: the browser's own retry grows to seconds after a
      // refused connection and gives up on an HTTP error answer.
      source.close();
      clearTimeout(retryTimer);
      retryTimer = setTimeout(connect, RETRY_MS);
    };
  }

  // A silent stream (service hung, network gone without a reset) also counts as lost: after
  // 1 s without a frame the page says so, after 3 s it opens a new stream.
  setInterval(() => {
    const silent = performance.now() - stats.lastFrameAt;
    if (stats.connected && silent > 1000) {
      stats.connected = false;
      render();
    }
    if (stats.evicted) return;
    if (source && source.readyState === EventSource.OPEN && stats.lastFrameAt > 0 && silent > 3000) {
      stats.lastFrameAt = performance.now();  // one new stream per 3 s of silence
      connect();
    }
  }, 250);

  // ---- browser joystick (Gamepad API or keyboard), when the service accepts it ------------
  const KEYS = {
    KeyW: ['left', 'y', 1], KeyS: ['left', 'y', -1], KeyA: ['left', 'x', -1], KeyD: ['left', 'x', 1],
    KeyI: ['right', 'y', 1], KeyK: ['right', 'y', -1], KeyJ: ['right', 'x', -1], KeyL: ['right', 'x', 1],
  };
  const held = new Set();
  let inputTimer = null;
  let wasActive = false;
  let inFlight = false;

  function inputAxes() {
    const out = new Map();  // "stick.axis" -> deflection
    for (const a of layout.axes) if (a.stick) out.set(a.stick + '.' + a.axis, 0);
    const pads = navigator.getGamepads ? Array.from(navigator.getGamepads()).filter(Boolean) : [];
    let device = 'keyboard';
    if (pads.length) {
      // Standard mapping: axes 0/1 left stick, 2/3 right stick; screen y is down = pull back.
      const g = pads[0].axes;
      const set = (k, v) => { if (out.has(k) && v !== undefined) out.set(k, Math.max(-1, Math.min(1, v))); };
      set('left.x', g[0]); set('left.y', g[1] === undefined ? undefined : -g[1]);
      set('right.x', g[2]); set('right.y', g[3] === undefined ? undefined : -g[3]);
      device = 'gamepad';
    }
    for (const code of held) {
      const [s, ax, v] = KEYS[code];
      const k = s + '.' + ax;
      if (out.has(k)) out.set(k, Math.max(-1, Math.min(1, out.get(k) + v)));
    }
    return { out, device, pads };
  }

  function sendInput() {
    const { out, device, pads } = inputAxes();
    const active = pads.length > 0 || Array.from(out.values()).some((v) => v !== 0);
    text($('input'), (pads.length ? 'Gamepad: ' + pads[0].id : 'Keyboard: W A S D left stick, I J K L right stick') +
                     (active ? ' (sending)' : ''));
    if (!active && !wasActive) return;  // idle: leave the topic to real joysticks
    if (inFlight) return;               // the next tick sends (also the final release)
    wasActive = active;
    inFlight = true;
    const axes = Array.from(out, ([k, v]) => ({ stick: k.split('.')[0], axis: k.split('.')[1], deflection: v }));
    fetch('api/joystick', {
      method: 'POST', headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify({ axes, device }),
    }).then((r) => { if (r.ok) stats.posted++; else stats.postErrors++; })
      .catch(() => { stats.postErrors++; })
      .finally(() => { inFlight = false; });
  }

  function setupInput() {
    const on = layout.accept_browser_joystick && params.get('input') !== 'off';
    if (!on) {
      if (inputTimer) clearInterval(inputTimer);
      inputTimer = null;
      text($('input'), '');
      return;
    }
    if (!inputTimer) inputTimer = setInterval(sendInput, 1000 / (layout.update_rate_hz || 25));
  }
  window.addEventListener('keydown', (e) => { if (KEYS[e.code]) { held.add(e.code); e.preventDefault(); } });
  window.addEventListener('keyup', (e) => { held.delete(e.code); });
  window.addEventListener('blur', () => held.clear());

  // ---- start ----------------------------------------------------------------------------
  function start() {
    loadLayout().then(connect).catch(() => {
      stats.errors++;
      setTimeout(start, 1000);
    });
  }
  start();
})();
