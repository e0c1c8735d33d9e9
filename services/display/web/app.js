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
    lastFrameAt: 0, posted: 0, postErrors: 0, layoutLoads: 0,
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
    render();
  }
  for (const b of document.querySelectorAll('#modes button')) {
    b.addEventListener('click', () => setMode(b.dataset.mode, true));
  }
  if (params.get('buttons') === '0') document.body.classList.add('no-buttons');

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
      const pad = make('div', 'pad');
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
          make('div', 'end top', cross, a.positive_words);
          make('div', 'end bottom', cross, a.negative_words);
        } else {
          make('div', 'end right', cross, a.positive_words);
          make('div', 'end left', cross, a.negative_words);
        }
        const r = make('div', 'readout', readouts);
        r.dataset.stick = a.stick;
        r.dataset.axis = a.axis;
        els.axes[ai] = { a, track, fill, op, readout: r, vertical: a.axis === 'y' };
      }
      make('div', 'knob', pad);
      cross.appendChild(pad);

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
    setupInput();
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
    const line = (has ? 'Do: ' + view.desired_text : 'No advice') +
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

  function render() {
    if (!layout) return;
    const f = frame;
    const live = stats.connected && f !== null && performance.now() - stats.lastFrameAt < 1000;
    text($('policy'), f && f.policy_version ? 'v' + f.policy_version : '–');
    text($('subgoal'), f && f.subgoal >= 0 ? String(f.subgoal) : '–');
    text($('robot'), f && f.robot_id ? f.robot_id : '–');

    const why = [];
    if (!live) why.push('no updates from the display service');
    else {
      if (f.instruction_stale) {
        why.push(f.instruction_age === null ? 'no instruction received'
                                            : 'no instruction for ' + fmtAge(f.instruction_age));
      }
      if (f.joystick_stale) {
        why.push(f.joystick_age === null ? 'no joystick input received'
                                         : 'no joystick input for ' + fmtAge(f.joystick_age));
      }
    }
    const stale = why.length > 0;
    $('stale').hidden = !stale;
    text($('stale-why'), '— ' + why.join(', '));
    document.body.classList.toggle('stale', stale);
    const advice = live && f.guidance;
    const statusLine = live && !f.guidance && f.status_text ? f.status_text : '';
    $('status').hidden = statusLine === '' || mode === 'none';
    text($('status'), cap(statusLine));

    const dead = layout.deadzone || 0;
    els.axes.forEach((e, i) => {
      if (!e) return;
      const view = live && f.axes[i] ? f.axes[i] : { desired: null, actual: null, matched: false };
      drawAxis(e, view, advice, dead);
    });
    drawPlan(advice ? f : null);
    els.sticks.forEach((e, i) => {
      const s = advice && f.sticks[i] ? f.sticks[i].state : 'none';
      e.circle.dataset.state = s;
      text(e.glyph, STICK_WORDS[s][0]);
      text(e.word, STICK_WORDS[s][1]);
    });

    if (f) {
      text($('ages'), 'Instruction: ' + fmtAge(f.instruction_age) + ' · Joystick: ' +
                      fmtAge(f.joystick_age) + ' · ' + stats.rateHz.toFixed(0) + ' updates/s');
      text($('services'), f.services.length === 0 ? 'Services: none seen' :
           'Services: ' + f.services.map((s) => s.name + ' ' + s.state).join(', '));
    }
  }

  // ---- connection -----------------------------------------------------------------------
  function setConn(state, label) {
    const c = $('conn');
    c.dataset.state = state;
    text(c, label);
  }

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
    if (!stats.connected) {
      stats.connected = true;
      setConn('live', '● LIVE');
    }
    render();
  }

  const RETRY_MS = 500;
  let retryTimer = null;
  function connect() {
    if (source) source.close();
    setConn(stats.opened ? 'reconnecting' : 'connecting',
            stats.opened ? '↻ RECONNECTING…' : 'CONNECTING…');
    source = new EventSource('events');
    source.onopen = () => {
      stats.opened++;
      // The service may have restarted with another robot description: reload the layout.
      loadLayout().catch(() => {});
    };
    source.onmessage = onFrame;
    source.onerror = () => {
      stats.errors++;
      stats.connected = false;
      setConn('reconnecting', '↻ RECONNECTING…');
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
      setConn('reconnecting', '↻ RECONNECTING…');
      render();
    }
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
      setConn('reconnecting', '↻ RECONNECTING…');
      setTimeout(start, 1000);
    });
  }
  start();
})();
