// fmp view's page: draws what loader.js decoded with three.js (no kinematics here: every link
// pose comes from fmp's own FK), animates the paths and shows the best-of-N candidate fan.
(function () {
  'use strict';
  const L = window.FmpViewLoader;
  const status = { ready: false };
  const statusEl = document.getElementById('fmp-status');
  function publish() { statusEl.textContent = JSON.stringify(status); }
  const esc = t => String(t).replace(/[&<>"]/g, c => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]);
  let view;
  try {
    view = L.load(window.FMP_VIEW);
  } catch (e) {
    status.error = String(e.message || e);
    publish();
    document.getElementById('notes').textContent = 'Cannot show this view: ' + status.error;
    return;
  }

  const canvas = document.getElementById('view');
  const renderer = new THREE.WebGLRenderer({ canvas: canvas, antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(1);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf4f5f7);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8890a0, 0.75));
  const sun = new THREE.DirectionalLight(0xffffff, 0.55);
  sun.position.set(1.5, -2.0, 3.0);
  scene.add(sun);

  function geometryOf(mesh) {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(mesh.positions, 3));
    g.setIndex(new THREE.BufferAttribute(mesh.indices, 1));
    g.computeVertexNormals();
    return g;
  }
  function lineOf(tip, color, opacity) {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(tip, 3));
    const m = new THREE.LineBasicMaterial({ color: color, transparent: opacity < 1, opacity: opacity });
    return new THREE.Line(g, m);
  }
  function ball(p, radius, color) {
    const s = new THREE.Mesh(new THREE.SphereGeometry(radius, 16, 12), new THREE.MeshLambertMaterial({ color: color }));
    s.position.set(p[0], p[1], p[2]);
    return s;
  }

  // The scene: its surface, its point cloud.
  const sceneMesh = new THREE.Mesh(geometryOf(view.scene), new THREE.MeshLambertMaterial({ color: 0x8d99ae, side: THREE.DoubleSide }));
  scene.add(sceneMesh);
  let cloud = null;
  if (view.points) {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(view.points.positions, 3));
    cloud = new THREE.Points(g, new THREE.PointsMaterial({ color: 0x1f77b4, size: 0.006 }));
    cloud.visible = false;
    scene.add(cloud);
  }

  // Robots: one per motion, plus translucent start and goal ghosts. Link meshes share geometry.
  const linkGeometries = view.robot ? view.robot.links.map(geometryOf) : [];
  function robotOf(color, opacity) {
    const group = new THREE.Group();
    const material = new THREE.MeshLambertMaterial({ color: color, transparent: opacity < 1, opacity: opacity, depthWrite: opacity >= 1 });
    for (const g of linkGeometries) {
      const m = new THREE.Mesh(g, material);
      m.matrixAutoUpdate = false;
      group.add(m);
    }
    scene.add(group);
    return group;
  }
  function pose(robot, motion, frame) {
    robot.children.forEach((m, i) => {
      m.matrix.fromArray(L.poseMatrix(motion, frame, i));
      m.matrixWorldNeedsUpdate = true;
    });
  }
  const layers = document.getElementById('layers');
  function toggle(label, color, object, on) {
    const row = document.createElement('label');
    const box = document.createElement('input');
    box.type = 'checkbox';
    box.checked = on;
    box.onchange = () => { object.visible = box.checked; render(); };
    object.visible = on;
    row.appendChild(box);
    if (color !== null) {
      const sw = document.createElement('span');
      sw.className = 'swatch';
      sw.style.background = '#' + color.toString(16).padStart(6, '0');
      row.appendChild(sw);
    }
    row.appendChild(document.createTextNode(label));
    layers.appendChild(row);
  }

  let mainRobot = null;  // the first drawn robot: its screen box is published for tests
  const animated = [];
  if (view.start && view.goal) {
    const s = robotOf(0x2ca02c, view.motions.length ? 0.22 : 0.85);
    pose(s, view.start, 0);
    const g = robotOf(0x1f77b4, view.motions.length ? 0.22 : 0.6);
    pose(g, view.goal, 0);
    toggle('start', 0x2ca02c, s, true);
    toggle('goal', 0x1f77b4, g, true);
    if (!view.motions.length) mainRobot = s;
  } else if (view.start) {
    const s = robotOf(0xff7f0e, 1);
    pose(s, view.start, 0);
    toggle('robot (neutral)', 0xff7f0e, s, true);
    mainRobot = s;
  }
  if (view.goal_tip) {
    const marker = ball(view.goal_tip, 0.015, 0x1f77b4);
    scene.add(marker);
  }
  view.motions.forEach((m, i) => {
    const group = new THREE.Group();
    const robot = robotOf(m.color, 1);
    scene.remove(robot);
    group.add(robot);
    group.add(lineOf(m.tip, m.color, 1));
    scene.add(group);
    animated.push({ motion: m, robot: robot });
    toggle(m.label + (m.info && m.info.status ? ' — ' + m.info.status : ''), m.color, group, true);
    if (i === 0) mainRobot = robot;
  });
  if (cloud) toggle('point cloud (' + view.points.count + ')', 0x1f77b4, cloud, false);

  // The fan: each candidate's tip trace coloured by verdict, its first collision marked, the chosen one thick.
  if (view.fan) {
    const fan = new THREE.Group();
    for (const c of view.fan.candidates) {
      fan.add(lineOf(c.tip, L.verdictColor(c.verdict), c.chosen ? 1 : 0.55));
      if (c.first_collision >= 0) {
        const k = 3 * Math.min(c.first_collision, c.tip.length / 3 - 1);
        fan.add(ball([c.tip[k], c.tip[k + 1], c.tip[k + 2]], 0.008, 0xd62728));
      }
      if (c.chosen) {
        const pts = [];
        for (let k = 0; k < c.tip.length; k += 3) pts.push(new THREE.Vector3(c.tip[k], c.tip[k + 1], c.tip[k + 2]));
        if (pts.length >= 2) {
          const tube = new THREE.TubeGeometry(new THREE.CatmullRomCurve3(pts), Math.min(512, 4 * pts.length), 0.006, 8, false);
          fan.add(new THREE.Mesh(tube, new THREE.MeshLambertMaterial({ color: 0xffbf00 })));
        }
      }
    }
    scene.add(fan);
    const s = L.summary(view);
    document.getElementById('fan-title').hidden = false;
    document.getElementById('fan').innerHTML =
      '<div>' + esc(view.fan.planner) + ': ' + s.candidates + ' candidates</div>' +
      '<div><span class="swatch" style="background:#2ca02c"></span>valid ' + s.valid + '</div>' +
      '<div><span class="swatch" style="background:#d62728"></span>collision ' + s.collision + ' (red dot: first waypoint in collision' +
      (view.fan.safety_distance_m > 0 ? ' or nearer than ' + (1000 * view.fan.safety_distance_m).toFixed(0) + ' mm' : '') + ')</div>' +
      '<div><span class="swatch" style="background:#9a9a9a"></span>goal missed ' + s.goal_missed + '</div>' +
      '<div><span class="swatch" style="background:#ffbf00"></span>chosen: ' +
      (view.fan.chosen >= 0 ? 'candidate ' + view.fan.chosen : 'none (the run stopped before choosing)') +
      (view.fan.chosen_matches === true ? ' (= the stored path)' : view.fan.chosen_matches === false ? ' (differs from the stored path)' : '') + '</div>';
    toggle('candidate fan', null, fan, true);
  }

  // Text: what this is.
  const title = view.task ? 'task ' + view.task.problem_id : view.problem_id ? 'problem ' + view.problem_id : 'scene ' + view.scene_id;
  document.getElementById('title').textContent = 'fmp view — ' + title;
  document.title = 'fmp view — ' + title;
  let info = esc(view.family) + ' · scene ' + view.scene_id + ' · ' + view.scene.obstacles + ' obstacles · ' + esc(view.db);
  if (view.task) {
    info += '<br>' + view.task.planners.map(p => esc(p.label) + ': ' + esc(p.status) + ' (' + p.time_s.toFixed(3) + ' s)' + (p.path ? '' : ', no path')).join('<br>');
  }
  document.getElementById('info').innerHTML = info;
  document.getElementById('notes').innerHTML = (view.notes || []).map(n => '<p>' + esc(n) + '</p>').join('');

  // Camera: looks at the scene and robot from a fixed direction; z is up.
  const box = new THREE.Box3().setFromObject(sceneMesh);
  if (mainRobot) box.union(new THREE.Box3().setFromObject(mainRobot));
  const center = box.getCenter(new THREE.Vector3());
  const size = Math.max(0.5, box.getSize(new THREE.Vector3()).length());
  const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
  camera.up.set(0, 0, 1);
  // From the robot's side of the scene (shelves and cabinets open towards the robot), a little off-axis.
  const sceneCenter = new THREE.Box3().setFromObject(sceneMesh).getCenter(new THREE.Vector3());
  const azimuth = Math.hypot(sceneCenter.x, sceneCenter.y) > 0.05 ? Math.atan2(-sceneCenter.y, -sceneCenter.x) + 0.6 : -0.9;
  const orbit = { azimuth: azimuth, elevation: 0.45, distance: 1.25 * size, target: center.clone() };
  function placeCamera() {
    const ce = Math.cos(orbit.elevation);
    camera.position.set(orbit.target.x + orbit.distance * ce * Math.cos(orbit.azimuth),
                        orbit.target.y + orbit.distance * ce * Math.sin(orbit.azimuth),
                        orbit.target.z + orbit.distance * Math.sin(orbit.elevation));
    camera.lookAt(orbit.target);
  }
  function resize() {
    const w = canvas.clientWidth, h = canvas.clientHeight;
    renderer.setSize(w, h, false);
    camera.aspect = w / Math.max(1, h);
    camera.updateProjectionMatrix();
  }

  // Time: every motion spans [0, 1]; a scrubber, play and pause.
  const hash = L.parseHash(window.location.hash);
  if (hash.size) {
    canvas.style.width = hash.size[0] + 'px';
    canvas.style.height = hash.size[1] + 'px';
  }
  let time = hash.t, playing = hash.play && animated.length > 0;
  const longest = animated.reduce((n, a) => Math.max(n, a.motion.frames), 1);
  const duration = Math.max(2, longest / 60);  // seconds for t = 0 -> 1
  const scrub = document.getElementById('scrub'), playButton = document.getElementById('play');
  function setTime(t) {
    time = Math.max(0, Math.min(1, t));
    for (const a of animated) pose(a.robot, a.motion, L.frameAt(a.motion, time));
    scrub.value = String(Math.round(time * 1000));
    document.getElementById('frame').textContent = animated.length ? 'frame ' + L.frameAt(animated[0].motion, time) + '/' + (animated[0].motion.frames - 1) : '';
  }
  scrub.oninput = () => { playing = false; playButton.textContent = 'Play'; setTime(scrub.value / 1000); render(); };
  playButton.onclick = () => { playing = !playing; playButton.textContent = playing ? 'Pause' : 'Play'; if (playing && time >= 1) time = 0; };
  playButton.textContent = playing ? 'Pause' : 'Play';
  playButton.disabled = animated.length === 0;

  // Orbit with the mouse: drag rotates, shift-drag pans, the wheel zooms.
  let drag = null;
  canvas.addEventListener('pointerdown', e => { drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey }; canvas.setPointerCapture(e.pointerId); });
  canvas.addEventListener('pointerup', () => { drag = null; });
  canvas.addEventListener('pointermove', e => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX;
    drag.y = e.clientY;
    if (drag.pan) {
      const right = new THREE.Vector3().crossVectors(camera.getWorldDirection(new THREE.Vector3()), camera.up).normalize();
      const s = orbit.distance / 800;
      orbit.target.addScaledVector(right, -dx * s).addScaledVector(camera.up, dy * s);
    } else {
      orbit.azimuth -= dx * 0.008;
      orbit.elevation = Math.max(-1.5, Math.min(1.5, orbit.elevation + dy * 0.008));
    }
    placeCamera();
    render();
  });
  canvas.addEventListener('wheel', e => { e.preventDefault(); orbit.distance *= Math.exp(e.deltaY * 0.001); placeCamera(); render(); }, { passive: false });
  window.addEventListener('resize', () => { resize(); render(); });
  window.addEventListener('hashchange', () => {
    const h = L.parseHash(window.location.hash);
    playing = h.play && animated.length > 0;
    playButton.textContent = playing ? 'Pause' : 'Play';
    setTime(h.t);
    render();
  });

  // Screen rectangle (canvas pixels) of an object's bounding box: what the browser test checks.
  function screenBox(object) {
    const b = new THREE.Box3().setFromObject(object);
    if (b.isEmpty()) return null;
    const w = canvas.clientWidth, h = canvas.clientHeight;
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    for (let i = 0; i < 8; ++i) {
      const p = new THREE.Vector3(i & 1 ? b.max.x : b.min.x, i & 2 ? b.max.y : b.min.y, i & 4 ? b.max.z : b.min.z).project(camera);
      const x = (p.x + 1) / 2 * w, y = (1 - p.y) / 2 * h;
      x0 = Math.min(x0, x); y0 = Math.min(y0, y); x1 = Math.max(x1, x); y1 = Math.max(y1, y);
    }
    return [Math.round(x0), Math.round(y0), Math.round(x1), Math.round(y1)];
  }
  function render() {
    renderer.render(scene, camera);
  }

  resize();
  placeCamera();
  setTime(time);
  render();
  status.ready = true;
  status.first_frame_ms = Math.round(performance.now());  // since navigation start: parsing three.js and data.js included
  status.t = time;
  status.frames = animated.map(a => L.frameAt(a.motion, time));
  status.canvas = [canvas.clientWidth, canvas.clientHeight];
  status.robot_box = mainRobot ? screenBox(mainRobot) : null;
  status.scene_box = screenBox(sceneMesh);
  status.summary = L.summary(view);
  publish();

  let last = performance.now();
  function tick(now) {
    const dt = (now - last) / 1000;
    last = now;
    if (playing) {
      setTime(time + dt / duration);
      if (time >= 1) { playing = false; playButton.textContent = 'Play'; }
      render();
    }
    requestAnimationFrame(tick);
  }
  requestAnimationFrame(tick);
})();
