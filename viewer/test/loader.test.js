// The page's data loader against a known small export (fixture/data.js, written by ../tools/make_fixture.js).
'use strict';
const test = require('node:test');
const assert = require('node:assert/strict');
const fs = require('fs');
const path = require('path');
const L = require('../loader.js');

const text = fs.readFileSync(path.join(__dirname, 'fixture', 'data.js'), 'utf8');
const raw = () => L.parseDataScript(text);

test('decodes meshes, points and motions into typed arrays of the stated sizes', () => {
  const v = L.load(raw());
  assert.deepEqual(Array.from(v.scene.positions), [0, 0, 0, 1, 0, 0, 0, 1, 0]);
  assert.deepEqual(Array.from(v.scene.indices), [0, 1, 2]);
  assert.deepEqual(Array.from(v.points.positions), [0, 0, 1, 0, 0, 2]);
  assert.equal(v.robot.links.length, 2);
  assert.equal(v.motions[0].frames, 2);
  assert.equal(v.motions[0].poses.length, 2 * 2 * 12);
  assert.equal(v.motions[0].color, L.MOTION_COLORS[0]);
});

test('poseMatrix gives three.js column-major 4x4 matrices of the stored link poses', () => {
  const m = L.load(raw()).motions[0];
  assert.deepEqual(L.poseMatrix(m, 0, 0), [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]);
  assert.deepEqual(L.poseMatrix(m, 1, 0), [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1, 2, 3, 1]);
  assert.deepEqual(L.poseMatrix(m, 1, 1), [0, 1, 0, 0, -1, 0, 0, 0, 0, 0, 1, 0, 0.5, 0, 0, 1]);
  assert.deepEqual(L.poseMatrix(m, 9, 0), L.poseMatrix(m, 1, 0), 'frames past the end clamp to the last');
});

test('frameAt maps animation time to frames, clamped', () => {
  const m = { frames: 11 };
  assert.equal(L.frameAt(m, 0), 0);
  assert.equal(L.frameAt(m, 0.5), 5);
  assert.equal(L.frameAt(m, 1), 10);
  assert.equal(L.frameAt(m, 2), 10);
  assert.equal(L.frameAt(m, -1), 0);
});

test('the fan keeps verdicts, marks the chosen candidate and is counted', () => {
  const v = L.load(raw());
  assert.equal(v.fan.candidates[1].chosen, true);
  assert.equal(v.fan.candidates[0].chosen, false);
  assert.deepEqual(Array.from(v.fan.candidates[0].tip), [0, 0, 0, 1, 1, 1]);
  assert.deepEqual(L.summary(v), { motions: 1, candidates: 2, valid: 1, collision: 1, goal_missed: 0 });
  assert.equal(L.verdictColor('collision'), 0xd62728);
  assert.throws(() => L.verdictColor('maybe'), /unknown verdict "maybe"/);
});

test('the address hash pauses at a time or plays', () => {
  assert.deepEqual(L.parseHash(''), { t: 0, play: true, size: null });
  assert.deepEqual(L.parseHash('#t=0.25'), { t: 0.25, play: false, size: null });
  assert.deepEqual(L.parseHash('#t=7'), { t: 1, play: false, size: null });
  assert.deepEqual(L.parseHash('#t=1&size=640x480'), { t: 1, play: false, size: [640, 480] });
});

test('bad exports are refused with what is wrong', () => {
  assert.throws(() => L.parseDataScript('var x = 1;'), /expected "window.FMP_VIEW = \{...\};"/);
  assert.throws(() => L.load(Object.assign(raw(), { format: 'fmp-view/0' })), /format fmp-view\/0, expected fmp-view\/1/);
  const short = raw();
  short.motions[0].frames = 3;
  assert.throws(() => L.load(short), /motions\[0\]\.poses: 48 values, expected 72/);
  const bad = raw();
  bad.scene.indices = Buffer.from(new Uint32Array([0, 1, 5]).buffer).toString('base64');
  assert.throws(() => L.load(bad), /scene\.indices\[2\] = 5 >= 3 vertices/);
  const odd = raw();
  odd.points.positions = 'AAAA';  // 3 bytes
  assert.throws(() => L.load(odd), /points\.positions: 3 bytes is not a whole number of 4-byte values/);
});
