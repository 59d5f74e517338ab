// Writes test/fixture/data.js: a known small export in fmp view's format (fmp-view/1), by hand, so the
// loader's tests compare against values chosen here. Run: node tools/make_fixture.js
'use strict';
const fs = require('fs');
const path = require('path');
const f32 = a => Buffer.from(new Float32Array(a).buffer).toString('base64');
const u32 = a => Buffer.from(new Uint32Array(a).buffer).toString('base64');
const tri = { vertices: 3, triangles: 1, positions: f32([0, 0, 0, 1, 0, 0, 0, 1, 0]), indices: u32([0, 1, 2]) };
// Two links; frame 0 identity for both, frame 1: link 0 translated (1, 2, 3), link 1 rotated 90 deg about z.
const I = [1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0];
const T = [1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 2, 3];
const Rz = [0, 1, 0, -1, 0, 0, 0, 0, 1, 0.5, 0, 0];  // columns: x -> y, y -> -x; translation (0.5, 0, 0)
const motion = (frames, poses, tip) => ({ frames, waypoints: frames, waypoint_frames: [...Array(frames).keys()], poses: f32(poses), tip: f32(tip) });
const data = {
  format: 'fmp-view/1', code_version: 'fixture', db: 'fixture.db', scene_id: 7, family: 'tabletop', notes: ['a note'],
  scene: Object.assign({ obstacles: 1 }, tri),
  points: { count: 2, positions: f32([0, 0, 1, 0, 0, 2]) },
  robot: { name: 'two-link', dof: 2, joints: ['a', 'b'], links: [Object.assign({ name: 'l0' }, tri), Object.assign({ name: 'l1' }, tri)] },
  problem_id: 3,
  start: motion(1, [...I, ...I], [0, 0, 0]),
  goal: motion(1, [...T, ...Rz], [1, 2, 3]),
  goal_tip: [1, 2, 3],
  motions: [Object.assign({ label: 'expert (success)', info: { trajectory_id: 5 } }, motion(2, [...I, ...I, ...T, ...Rz], [0, 0, 0, 1, 2, 3]))],
  fan: {
    planner: 'fmp-2', eval_run_id: 1, model: 'm.pt', chosen: 1, chosen_matches: true, valid: 1, collision: 1, goal_missed: 0,
    candidates: [
      { verdict: 'collision', goal_waypoint: 1, first_collision: 1, tip: f32([0, 0, 0, 1, 1, 1]) },
      { verdict: 'valid', goal_waypoint: 1, first_collision: -1, tip: f32([0, 0, 0, 1, 2, 3]) },
    ],
  },
};
fs.mkdirSync(path.join(__dirname, '..', 'test', 'fixture'), { recursive: true });
fs.writeFileSync(path.join(__dirname, '..', 'test', 'fixture', 'data.js'), 'window.FMP_VIEW = ' + JSON.stringify(data) + ';\n');
