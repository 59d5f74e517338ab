// fmp view's data loader: decodes what `fmp view` writes into data.js (window.FMP_VIEW) and
// answers the page's questions about it (a link's pose at a frame, a candidate's colour). It
// runs in the browser (window.FmpViewLoader) and in node (require), where its tests run.
(function (root, factory) {
  if (typeof module === 'object' && module.exports) module.exports = factory();
  else root.FmpViewLoader = factory();
})(typeof self !== 'undefined' ? self : this, function () {
  'use strict';

  const FORMAT = 'fmp-view/1';
  const VERDICT_COLORS = { valid: 0x2ca02c, collision: 0xd62728, goal_missed: 0x9a9a9a };
  const MOTION_COLORS = [0xff7f0e, 0x9467bd, 0x17becf, 0x8c564b, 0xe377c2, 0xbcbd22, 0x7f7f7f, 0x1f77b4];

  function bytesOf(b64) {
    if (typeof Buffer !== 'undefined') {
      const b = Buffer.from(b64, 'base64');
      return new Uint8Array(b.buffer, b.byteOffset, b.byteLength);
    }
    const s = atob(b64);
    const out = new Uint8Array(s.length);
    for (let i = 0; i < s.length; ++i) out[i] = s.charCodeAt(i);
    return out;
  }

  function typed(b64, Type, what) {
    if (typeof b64 !== 'string') throw new Error(what + ': expected a base64 string, got ' + typeof b64);
    const bytes = bytesOf(b64);
    if (bytes.byteLength % Type.BYTES_PER_ELEMENT !== 0) {
      throw new Error(what + ': ' + bytes.byteLength + ' bytes is not a whole number of ' + Type.BYTES_PER_ELEMENT + '-byte values');
    }
    const copy = new Uint8Array(bytes.byteLength);  // aligned for the typed view
    copy.set(bytes);
    return new Type(copy.buffer);
  }

  function expectLength(array, n, what) {
    if (array.length !== n) throw new Error(what + ': ' + array.length + ' values, expected ' + n);
  }

  function decodeMesh(m, what) {
    const positions = typed(m.positions, Float32Array, what + '.positions');
    const indices = typed(m.indices, Uint32Array, what + '.indices');
    expectLength(positions, 3 * m.vertices, what + '.positions');
    expectLength(indices, 3 * m.triangles, what + '.indices');
    for (let i = 0; i < indices.length; ++i) {
      if (indices[i] >= m.vertices) throw new Error(what + '.indices[' + i + '] = ' + indices[i] + ' >= ' + m.vertices + ' vertices');
    }
    return Object.assign({}, m, { positions: positions, indices: indices });
  }

  function decodeMotion(m, links, what) {
    const poses = typed(m.poses, Float32Array, what + '.poses');
    const tip = typed(m.tip, Float32Array, what + '.tip');
    expectLength(poses, m.frames * links * 12, what + '.poses');
    expectLength(tip, m.frames * 3, what + '.tip');
    return Object.assign({}, m, { poses: poses, tip: tip, links: links });
  }

  /// The text of a data.js file -> the object it assigns.
  function parseDataScript(text) {
    const start = text.indexOf('=');
    const end = text.lastIndexOf(';');
    if (!/^\s*window\.FMP_VIEW\s*=/.test(text) || end < start) throw new Error('data.js: expected "window.FMP_VIEW = {...};"');
    return JSON.parse(text.slice(start + 1, end));
  }

  /// What fmp view wrote -> the same with typed arrays, checked.
  function load(raw) {
    if (!raw || raw.format !== FORMAT) throw new Error('not an fmp view (format ' + (raw && raw.format) + ', expected ' + FORMAT + ')');
    const view = Object.assign({}, raw);
    view.scene = decodeMesh(raw.scene, 'scene');
    if (raw.points) {
      view.points = { count: raw.points.count, positions: typed(raw.points.positions, Float32Array, 'points.positions') };
      expectLength(view.points.positions, 3 * raw.points.count, 'points.positions');
    }
    const links = raw.robot ? raw.robot.links.length : 0;
    if (raw.robot) view.robot = Object.assign({}, raw.robot, { links: raw.robot.links.map((l, i) => decodeMesh(l, 'robot.links[' + i + ']')) });
    if (raw.start) view.start = decodeMotion(raw.start, links, 'start');
    if (raw.goal) view.goal = decodeMotion(raw.goal, links, 'goal');
    view.motions = (raw.motions || []).map((m, i) => decodeMotion(m, links, 'motions[' + i + ']'));
    view.motions.forEach((m, i) => { m.color = MOTION_COLORS[i % MOTION_COLORS.length]; });
    if (raw.fan) {
      view.fan = Object.assign({}, raw.fan, {
        candidates: raw.fan.candidates.map((c, i) => {
          const tip = typed(c.tip, Float32Array, 'fan.candidates[' + i + '].tip');
          if (tip.length % 3 !== 0 || tip.length === 0) throw new Error('fan.candidates[' + i + '].tip: ' + tip.length + ' values');
          if (!(c.verdict in VERDICT_COLORS)) throw new Error('fan.candidates[' + i + '].verdict: unknown "' + c.verdict + '"');
          return Object.assign({}, c, { tip: tip, chosen: i === raw.fan.chosen });
        }),
      });
    }
    return view;
  }

  /// The 4x4 pose of drawn link `link` at `frame`, column-major (three.js Matrix4.elements).
  function poseMatrix(motion, frame, link) {
    const f = Math.max(0, Math.min(motion.frames - 1, frame));
    const o = (f * motion.links + link) * 12;
    const p = motion.poses;
    return [p[o], p[o + 1], p[o + 2], 0, p[o + 3], p[o + 4], p[o + 5], 0, p[o + 6], p[o + 7], p[o + 8], 0, p[o + 9], p[o + 10], p[o + 11], 1];
  }

  /// The frame of a motion at animation time t in [0, 1] (every motion spans the same time).
  function frameAt(motion, t) {
    const c = Math.max(0, Math.min(1, t));
    return Math.round(c * (motion.frames - 1));
  }

  function verdictColor(verdict) {
    if (!(verdict in VERDICT_COLORS)) throw new Error('unknown verdict "' + verdict + '"');
    return VERDICT_COLORS[verdict];
  }

  /// Counts the page shows in its legend.
  function summary(view) {
    const s = { motions: view.motions.length, candidates: 0, valid: 0, collision: 0, goal_missed: 0 };
    if (view.fan) {
      for (const c of view.fan.candidates) {
        ++s.candidates;
        ++s[c.verdict];
      }
    }
    return s;
  }

  /// "#t=0.5" pauses at that time, "#play" plays; no hash plays from the start. "size=WxH" fixes
  /// the canvas size in CSS pixels (screenshots that must match the page's reported boxes).
  function parseHash(hash) {
    const out = { t: 0, play: true, size: null };
    const text = (hash || '').replace(/^#/, '');
    for (const part of text.split('&')) {
      if (part === 'play') out.play = true;
      const m = /^t=([0-9.]+)$/.exec(part);
      if (m) {
        out.t = Math.max(0, Math.min(1, parseFloat(m[1])));
        out.play = false;
      }
      const z = /^size=([0-9]+)x([0-9]+)$/.exec(part);
      if (z) out.size = [parseInt(z[1], 10), parseInt(z[2], 10)];
    }
    return out;
  }

  return { FORMAT, VERDICT_COLORS, MOTION_COLORS, parseDataScript, load, poseMatrix, frameAt, verdictColor, summary, parseHash };
});
