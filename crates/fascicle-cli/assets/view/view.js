// fascicle view: the run (or surface) in 3D, and painting its attachments.
// Served by `fascicle view` (scene.json, save, run, status under the page's token address), or
// written with --html with the scene embedded (view and paint only).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const FREE = 0, MAX_ORIGINS = 4, INSERTION = MAX_ORIGINS + 1;
const REGION_NAMES = ['free', 'origin 1', 'origin 2', 'origin 3', 'origin 4', 'insertion'];
const REGION_COLORS = [
  [0.80, 0.80, 0.78], [0.95, 0.45, 0.05], [0.58, 0.30, 0.04], [0.98, 0.78, 0.12],
  [0.85, 0.35, 0.55], [0.15, 0.40, 0.90],
];
const TENDON_COLOR = [0.80, 0.72, 0.52];
const TERMINATIONS = ['reached insertion', 'left volume', 'stalled', 'too long'];
const TERMINATION_COLORS = [[0.16, 0.62, 0.56], [0.90, 0.22, 0.27], [0.96, 0.64, 0.38], [0.61, 0.36, 0.90]];
const VIRIDIS = [
  [0.267, 0.005, 0.329], [0.283, 0.141, 0.458], [0.254, 0.265, 0.530], [0.207, 0.372, 0.553],
  [0.164, 0.471, 0.558], [0.128, 0.567, 0.551], [0.135, 0.659, 0.518], [0.267, 0.749, 0.441],
  [0.478, 0.821, 0.318], [0.741, 0.873, 0.150], [0.993, 0.906, 0.144],
];

const $ = (id) => document.getElementById(id);
const embedded = $('scene');
const offline = embedded !== null;

function viridis(t) {
  if (!Number.isFinite(t)) return [0.6, 0.6, 0.6];
  const x = Math.min(Math.max(t, 0), 1) * (VIRIDIS.length - 1);
  const i = Math.min(Math.floor(x), VIRIDIS.length - 2), f = x - i;
  return [0, 1, 2].map((k) => VIRIDIS[i][k] * (1 - f) + VIRIDIS[i + 1][k] * f);
}
const css = (c) => `rgb(${c.map((v) => Math.round(v * 255)).join(',')})`;
const el = (tag, props = {}, ...children) => {
  const { dataset, ...rest } = props;
  const e = Object.assign(document.createElement(tag), rest);
  Object.assign(e.dataset, dataset || {});
  for (const c of children) e.append(c);
  return e;
};

// ---------------------------------------------------------------- three.js set-up
const canvas = $('canvas');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
renderer.setClearColor(0xffffff);
renderer.localClippingEnabled = true;
const scene3 = new THREE.Scene();
const camera = new THREE.PerspectiveCamera(35, 1, 0.1, 1e6);
// z up (a muscle's long axis in the scans and phantoms), set before the controls read it.
camera.up.set(0, 0, 1);
const controls = new OrbitControls(camera, canvas);
controls.enableDamping = false;
scene3.add(new THREE.HemisphereLight(0xffffff, 0x666666, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.4);
scene3.add(sun);
const clipPlane = new THREE.Plane(new THREE.Vector3(0, 0, -1), 0);

const state = {
  data: null, regions: null, undo: [], tool: 'orbit', region: 1,
  centroids: null, normals: null, areas: null, neighbours: null,
  surface: null, lines: null, ends: null, lineOfSegment: null,
  box: new THREE.Box3(), diag: 1, frameMs: [], drawnAt: [],
};
window.fascicleView = state; // read by the browser tests (timings, camera), never driven
state.camera = camera;

function resize() {
  const stage = $('stage');
  const w = stage.clientWidth, h = stage.clientHeight;
  renderer.setSize(w, h, false);
  $('lasso').width = w; $('lasso').height = h;
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
  requestDraw();
}
let drawQueued = false;
function requestDraw() {
  if (drawQueued) return;
  drawQueued = true;
  requestAnimationFrame(() => {
    drawQueued = false;
    const start = performance.now();
    sun.position.copy(camera.position);
    renderer.render(scene3, camera);
    state.frameMs.push(performance.now() - start);
    state.drawnAt.push(start);
    if (state.frameMs.length > 200) { state.frameMs.shift(); state.drawnAt.shift(); }
  });
}
controls.addEventListener('change', requestDraw);
window.addEventListener('resize', resize);

// ---------------------------------------------------------------- the surface
function buildSurface(s) {
  const nf = s.regions.length;
  const P = s.positions, T = s.triangles;
  const pos = new Float32Array(nf * 9);
  state.centroids = new Float32Array(nf * 3);
  state.normals = new Float32Array(nf * 3);
  state.areas = new Float64Array(nf);
  const a = new THREE.Vector3(), b = new THREE.Vector3(), c = new THREE.Vector3();
  const n = new THREE.Vector3(), e = new THREE.Vector3();
  for (let f = 0; f < nf; f++) {
    for (let k = 0; k < 3; k++) {
      const v = T[3 * f + k];
      pos.set([P[3 * v], P[3 * v + 1], P[3 * v + 2]], 9 * f + 3 * k);
    }
    a.fromArray(pos, 9 * f); b.fromArray(pos, 9 * f + 3); c.fromArray(pos, 9 * f + 6);
    n.subVectors(b, a).cross(e.subVectors(c, a));
    state.areas[f] = n.length() / 2;
    n.normalize();
    state.normals.set([n.x, n.y, n.z], 3 * f);
    state.centroids.set([(a.x + b.x + c.x) / 3, (a.y + b.y + c.y) / 3, (a.z + b.z + c.z) / 3], 3 * f);
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(pos, 3));
  // RGBA: free faces as see-through as the opacity slider says, attachments and tendon less so.
  geometry.setAttribute('color', new THREE.BufferAttribute(new Float32Array(nf * 12), 4));
  geometry.computeVertexNormals();
  geometry.computeBoundingBox();
  const material = new THREE.MeshLambertMaterial({
    vertexColors: true, transparent: true,
    side: THREE.DoubleSide, depthWrite: false, clippingPlanes: [],
  });
  const mesh = new THREE.Mesh(geometry, material);
  mesh.renderOrder = 2;
  state.neighbours = faceNeighbours(T, nf);
  return mesh;
}

// Per face, the faces sharing an edge with it (by vertex indices), flattened with offsets.
function faceNeighbours(T, nf) {
  const edges = new Map();
  const nb = Array.from({ length: nf }, () => []);
  for (let f = 0; f < nf; f++) {
    for (let k = 0; k < 3; k++) {
      const u = T[3 * f + k], v = T[3 * f + (k + 1) % 3];
      const key = Math.min(u, v) * 4294967296 + Math.max(u, v);
      const other = edges.get(key);
      if (other === undefined) edges.set(key, f);
      else { nb[f].push(other); nb[other].push(f); }
    }
  }
  return nb;
}

function paintColors() {
  const colors = state.surface.geometry.attributes.color;
  const free = Number($('opacity').value);
  const tendon = $('showTendon').checked ? state.data.surface.tendon : null;
  for (let f = 0; f < state.regions.length; f++) {
    const r = state.regions[f], isTendon = tendon && tendon[f] && r === FREE;
    const c = isTendon ? TENDON_COLOR : REGION_COLORS[r] || REGION_COLORS[0];
    const alpha = isTendon ? Math.max(free, 0.5) : r === FREE ? free : Math.max(free, 0.65);
    for (let k = 0; k < 3; k++) colors.setXYZW(3 * f + k, c[0], c[1], c[2], alpha);
  }
  colors.needsUpdate = true;
  showAreas();
  requestDraw();
}

function showAreas() {
  const sum = new Float64Array(INSERTION + 1), count = new Uint32Array(INSERTION + 1);
  for (let f = 0; f < state.regions.length; f++) {
    sum[state.regions[f]] += state.areas[f];
    count[state.regions[f]]++;
  }
  const rows = [];
  for (let r = 1; r <= INSERTION; r++) {
    if (!count[r]) continue;
    rows.push(el('tr', {},
      el('td', {}, el('span', { className: 'swatch', style: `background:${css(REGION_COLORS[r])}` }), REGION_NAMES[r]),
      el('td', { className: 'area', dataset: { region: r } }, `${sum[r].toFixed(1)} mm², ${count[r]} faces`)));
  }
  $('areas').replaceChildren(...rows);
}

// ---------------------------------------------------------------- the fascicles
function lineValues(L, by) {
  const nLines = L.offsets.length - 1;
  const perLine = { length: L.length_mm, muscle: L.muscle_length_mm, pennation: L.pennation_deg }[by];
  if (by === 'potential') return { perPoint: L.potential, lo: 0, hi: 1, unit: '' };
  if (by === 'termination' || by === 'head') return { categorical: by };
  const values = perLine || new Array(nLines).fill(NaN);
  let lo = Infinity, hi = -Infinity;
  for (const v of values) if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  if (!(hi > lo)) { hi = lo + 1; }
  return { perLine: values, lo, hi, unit: by === 'pennation' ? '°' : ' mm' };
}

function buildLines(L) {
  const nLines = L.offsets.length - 1;
  let segments = 0;
  for (let i = 0; i < nLines; i++) segments += Math.max(L.offsets[i + 1] - L.offsets[i] - 1, 0);
  const pos = new Float32Array(segments * 6);
  state.lineOfSegment = new Uint32Array(segments);
  let s = 0;
  for (let i = 0; i < nLines; i++) {
    for (let p = L.offsets[i]; p + 1 < L.offsets[i + 1]; p++, s++) {
      pos.set(L.points.slice(3 * p, 3 * p + 6), 6 * s);
      state.lineOfSegment[s] = i;
    }
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(pos, 3));
  geometry.setAttribute('color', new THREE.BufferAttribute(new Float32Array(segments * 6), 3));
  const lines = new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ vertexColors: true, clippingPlanes: [] }));
  lines.renderOrder = 1;
  // The ends of the lines that stopped short of the insertion, in red.
  const ends = [];
  for (let i = 0; i < nLines; i++) {
    const last = L.offsets[i + 1] - 1;
    if (L.termination[i] !== 0 && last >= L.offsets[i]) ends.push(...L.points.slice(3 * last, 3 * last + 3));
  }
  const endGeometry = new THREE.BufferGeometry();
  endGeometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(ends), 3));
  const endPoints = new THREE.Points(endGeometry, new THREE.PointsMaterial({ color: 0xd62828, size: 6, sizeAttenuation: false, clippingPlanes: [] }));
  endPoints.renderOrder = 3;
  return [lines, endPoints];
}

// The run's internal sheets (attachment faces inside the muscle), in their attachment's colour.
function buildSheets(S) {
  const n = S.regions.length, col = new Float32Array(n * 12);
  for (let f = 0; f < n; f++) {
    const c = REGION_COLORS[S.regions[f]] || REGION_COLORS[0];
    for (let k = 0; k < 3; k++) col.set([c[0], c[1], c[2], 0.75], 12 * f + 4 * k);
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(Float32Array.from(S.positions), 3));
  geometry.setAttribute('color', new THREE.BufferAttribute(col, 4));
  geometry.computeVertexNormals();
  const mesh = new THREE.Mesh(geometry, new THREE.MeshLambertMaterial({
    vertexColors: true, transparent: true, side: THREE.DoubleSide, depthWrite: false, clippingPlanes: [] }));
  mesh.renderOrder = 2;
  return mesh;
}

// The DTI tracts compare scored, coloured by their angle to the field (0-90 degrees).
function buildTracts(T) {
  const n = T.offsets.length - 1;
  const pos = [], col = [];
  for (let i = 0; i < n; i++) {
    for (let p = T.offsets[i]; p + 1 < T.offsets[i + 1]; p++) {
      pos.push(...T.points.slice(3 * p, 3 * p + 6));
      for (const q of [p, p + 1]) col.push(...viridis(T.angle_deg[q] / 90));
    }
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(pos), 3));
  geometry.setAttribute('color', new THREE.BufferAttribute(new Float32Array(col), 3));
  const tracts = new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ vertexColors: true, clippingPlanes: [] }));
  tracts.renderOrder = 1;
  return tracts;
}

function colorLines() {
  const L = state.data.lines;
  if (!state.lines) { showLegend({}, ''); return; }
  const by = $('colorBy').value;
  const v = lineValues(L, by);
  const colors = state.lines.geometry.attributes.color;
  let s = 0;
  const nLines = L.offsets.length - 1;
  for (let i = 0; i < nLines; i++) {
    for (let p = L.offsets[i]; p + 1 < L.offsets[i + 1]; p++, s++) {
      for (let k = 0; k < 2; k++) {
        let c;
        if (v.categorical === 'termination') c = TERMINATION_COLORS[L.termination[i]] || [0, 0, 0];
        else if (v.categorical === 'head') c = REGION_COLORS[L.head[i]] || [0.4, 0.4, 0.4];
        else if (v.perPoint) c = viridis(v.perPoint[p + k]);
        else c = viridis((v.perLine[i] - v.lo) / (v.hi - v.lo));
        colors.setXYZ(2 * s + k, c[0], c[1], c[2]);
      }
    }
  }
  colors.needsUpdate = true;
  showLegend(v, by);
  requestDraw();
}

function tractLegend() {
  if (!state.tracts || !state.tracts.visible) return [];
  const stops = Array.from({ length: 11 }, (_, i) => css(viridis(i / 10))).join(',');
  return [el('div', { style: 'margin-top:4px' }, 'DTI tracts: angle to the field'),
    el('div', { className: 'bar', style: `background:linear-gradient(to right,${stops})` }),
    el('div', { style: 'display:flex;justify-content:space-between' }, el('span', {}, '0°'), el('span', {}, '90°'))];
}

function showLegend(v, by) {
  const legend = $('legend');
  if (!state.lines || state.data.lines.offsets.length < 2) {
    const extra = tractLegend();
    legend.replaceChildren(...extra);
    legend.style.display = extra.length ? '' : 'none';
    return;
  }
  legend.style.display = '';
  if (v.categorical) {
    // The categories the drawn lines hold.
    const L = state.data.lines, head = v.categorical === 'head';
    const present = new Set(head ? L.head : L.termination);
    const codes = head ? [0, 1, 2, 3, 4] : [0, 1, 2, 3];
    legend.replaceChildren(...codes.filter((c) => present.has(c)).map((c) => el('div', {},
      el('span', { className: 'swatch', style: `background:${css(head ? (REGION_COLORS[c] && c ? REGION_COLORS[c] : [0.4, 0.4, 0.4]) : TERMINATION_COLORS[c])}` }),
      head ? (c ? REGION_NAMES[c] : 'no head') : TERMINATIONS[c])), ...tractLegend());
    return;
  }
  const stops = Array.from({ length: 11 }, (_, i) => css(viridis(i / 10))).join(',');
  const label = { potential: 'potential', length: 'length', muscle: 'muscle length', pennation: 'pennation' }[by];
  const fmt = (x) => (by === 'potential' ? x.toFixed(2) : x.toFixed(1)) + v.unit;
  legend.replaceChildren(el('div', {}, label),
    el('div', { className: 'bar', style: `background:linear-gradient(to right,${stops})` }),
    el('div', { style: 'display:flex;justify-content:space-between' }, el('span', {}, fmt(v.lo)), el('span', {}, fmt(v.hi))),
    ...tractLegend());
}

// ---------------------------------------------------------------- loading a scene
async function fetchScene(lines) {
  if (offline) return JSON.parse(embedded.textContent);
  const q = lines === undefined ? '' : `?lines=${lines}`;
  const r = await fetch(`scene.json${q}`);
  if (!r.ok) throw new Error(await r.text());
  return r.json();
}

function showScene(data, keepCamera) {
  for (const o of [state.surface, state.lines, state.ends, state.tracts, state.sheets]) if (o) { scene3.remove(o); o.geometry.dispose(); }
  state.data = data;
  $('title').textContent = data.title;
  document.title = `${data.title} · fascicle view`;
  $('numbers').replaceChildren(...data.numbers.map(([k, v]) => el('tr', {}, el('td', {}, k), el('td', {}, v))));
  $('notes').replaceChildren(...data.notes.map((n) => el('div', { className: 'note' }, n)));
  $('lineCount').value = Math.max(0, data.lines.offsets.length - 1);
  // Without fascicles inside, the surface need not be see-through.
  if (!keepCamera) $('opacity').value = data.lines.offsets.length > 1 ? 0.35 : 0.85;
  state.surface = buildSurface(data.surface);
  state.regions = Uint8Array.from(data.surface.regions);
  state.undo = [];
  scene3.add(state.surface);
  [state.lines, state.ends] = data.lines.offsets.length > 1 ? buildLines(data.lines) : [null, null];
  if (state.lines) { scene3.add(state.lines); scene3.add(state.ends); }
  state.tracts = data.tracts && data.tracts.offsets.length > 1 ? buildTracts(data.tracts) : null;
  if (state.tracts) scene3.add(state.tracts);
  $('tractsToggle').hidden = !state.tracts;
  state.sheets = data.sheets ? buildSheets(data.sheets) : null;
  if (state.sheets) scene3.add(state.sheets);
  $('sheetsToggle').hidden = !state.sheets;
  $('tendonToggle').hidden = !data.surface.tendon;
  state.box.copy(state.surface.geometry.boundingBox);
  state.diag = state.box.getSize(new THREE.Vector3()).length();
  paintColors();
  colorLines();
  applyVisibility();
  applyClip();
  if (!keepCamera) look('-y');
}

function look(dir) {
  const c = state.box.getCenter(new THREE.Vector3());
  const axis = { x: new THREE.Vector3(1, 0, 0), y: new THREE.Vector3(0, 1, 0), z: new THREE.Vector3(0, 0, 1) }[dir[1]];
  const sign = dir[0] === '+' ? 1 : -1;
  // Looking along +x puts the camera on the -x side.
  const distance = state.diag / (2 * Math.tan(THREE.MathUtils.degToRad(camera.fov / 2))) * 1.1;
  camera.position.copy(c).addScaledVector(axis, -sign * distance);
  // Along z the view is a hair off the pole, where orbiting about z is well defined.
  if (dir[1] === 'z') camera.position.y -= 1e-3 * distance;
  camera.near = distance / 100; camera.far = distance * 10;
  camera.updateProjectionMatrix();
  controls.target.copy(c);
  controls.update();
  requestDraw();
}

function applyVisibility() {
  if (state.lines) { state.lines.visible = $('showLines').checked; state.ends.visible = $('showLines').checked; }
  if (state.tracts) state.tracts.visible = $('showTracts').checked;
  if (state.sheets) state.sheets.visible = $('showSheets').checked;
  colorLines();
  state.surface.visible = $('showSurface').checked;
  state.surface.material.depthWrite = Number($('opacity').value) >= 1;
  paintColors();
}

function applyClip() {
  const on = $('clip').checked;
  const axis = 'xyz'.indexOf($('clipAxis').value);
  const lo = state.box.min.getComponent(axis), hi = state.box.max.getComponent(axis);
  const at = lo + (hi - lo) * Number($('clipAt').value);
  const normal = new THREE.Vector3().setComponent(axis, -1);
  clipPlane.set(normal, at);
  for (const o of [state.surface, state.lines, state.ends, state.tracts, state.sheets]) if (o) o.material.clippingPlanes = on ? [clipPlane] : [];
  requestDraw();
}

// ---------------------------------------------------------------- painting
const pointer = new THREE.Vector2();
const raycaster = new THREE.Raycaster();
function rayAt(event) {
  const r = canvas.getBoundingClientRect();
  pointer.set(((event.clientX - r.left) / r.width) * 2 - 1, -((event.clientY - r.top) / r.height) * 2 + 1);
  raycaster.setFromCamera(pointer, camera);
  return raycaster;
}
function faceAt(event) {
  const hits = rayAt(event).intersectObject(state.surface);
  const hit = hits.find((h) => !$('clip').checked || clipPlane.distanceToPoint(h.point) >= 0);
  return hit ? { face: hit.faceIndex, point: hit.point } : null;
}
function facing(f) {
  const c = state.centroids, n = state.normals;
  const dx = camera.position.x - c[3 * f], dy = camera.position.y - c[3 * f + 1], dz = camera.position.z - c[3 * f + 2];
  return dx * n[3 * f] + dy * n[3 * f + 1] + dz * n[3 * f + 2] > 0;
}
function remember() {
  state.undo.push(state.regions.slice());
  if (state.undo.length > 50) state.undo.shift();
}
function brushAt(event) {
  const hit = faceAt(event);
  if (!hit) return;
  const r = Number($('brushSize').value) * state.diag, r2 = r * r, c = state.centroids;
  const p = hit.point;
  for (let f = 0; f < state.regions.length; f++) {
    const dx = c[3 * f] - p.x, dy = c[3 * f + 1] - p.y, dz = c[3 * f + 2] - p.z;
    if (dx * dx + dy * dy + dz * dz <= r2 && facing(f)) state.regions[f] = state.region;
  }
  state.regions[hit.face] = state.region;
  paintColors();
}
function fillAt(event) {
  const hit = faceAt(event);
  if (!hit) return;
  remember();
  const cosCrease = Math.cos(THREE.MathUtils.degToRad(Number($('crease').value) || 30));
  const n = state.normals, seen = new Uint8Array(state.regions.length);
  const stack = [hit.face];
  seen[hit.face] = 1;
  while (stack.length) {
    const f = stack.pop();
    state.regions[f] = state.region;
    for (const g of state.neighbours[f]) {
      if (seen[g]) continue;
      const cos = n[3 * f] * n[3 * g] + n[3 * f + 1] * n[3 * g + 1] + n[3 * f + 2] * n[3 * g + 2];
      if (cos >= cosCrease) { seen[g] = 1; stack.push(g); }
    }
  }
  paintColors();
}
function lassoPaint(loop) {
  if (loop.length < 3) return;
  remember();
  const r = canvas.getBoundingClientRect(), v = new THREE.Vector3(), c = state.centroids;
  const inside = (x, y) => {
    let odd = false;
    for (let i = 0, j = loop.length - 1; i < loop.length; j = i++) {
      const [xi, yi] = loop[i], [xj, yj] = loop[j];
      if ((yi > y) !== (yj > y) && x < ((xj - xi) * (y - yi)) / (yj - yi) + xi) odd = !odd;
    }
    return odd;
  };
  for (let f = 0; f < state.regions.length; f++) {
    if (!facing(f)) continue;
    v.set(c[3 * f], c[3 * f + 1], c[3 * f + 2]);
    if ($('clip').checked && clipPlane.distanceToPoint(v) < 0) continue;
    v.project(camera);
    const x = ((v.x + 1) / 2) * r.width, y = ((1 - v.y) / 2) * r.height;
    if (inside(x, y)) state.regions[f] = state.region;
  }
  paintColors();
}
function growShrink(grow) {
  remember();
  const before = state.regions.slice(), want = state.region;
  for (let f = 0; f < before.length; f++) {
    if (grow && before[f] === FREE && state.neighbours[f].some((g) => before[g] === want)) state.regions[f] = want;
    if (!grow && before[f] === want && state.neighbours[f].some((g) => before[g] !== want)) state.regions[f] = FREE;
  }
  paintColors();
}

let stroke = null;
canvas.addEventListener('pointerdown', (event) => {
  if (event.button !== 0 || state.tool === 'orbit' || !state.surface) return;
  canvas.setPointerCapture(event.pointerId);
  if (state.tool === 'fill') { fillAt(event); return; }
  remember();
  const r = canvas.getBoundingClientRect();
  stroke = { loop: [[event.clientX - r.left, event.clientY - r.top]] };
  if (state.tool === 'brush') brushAt(event);
});
canvas.addEventListener('pointermove', (event) => {
  if (!stroke) return;
  if (state.tool === 'brush') { brushAt(event); return; }
  const r = canvas.getBoundingClientRect();
  stroke.loop.push([event.clientX - r.left, event.clientY - r.top]);
  const g = $('lasso').getContext('2d');
  g.clearRect(0, 0, $('lasso').width, $('lasso').height);
  g.strokeStyle = css(REGION_COLORS[state.region]); g.lineWidth = 2;
  g.beginPath();
  stroke.loop.forEach(([x, y], i) => (i ? g.lineTo(x, y) : g.moveTo(x, y)));
  g.stroke();
});
canvas.addEventListener('pointerup', () => {
  if (!stroke) return;
  if (state.tool === 'lasso') {
    state.undo.pop(); // lassoPaint remembers for itself
    lassoPaint(stroke.loop);
    $('lasso').getContext('2d').clearRect(0, 0, $('lasso').width, $('lasso').height);
  }
  stroke = null;
});

// A click (no drag) on a fascicle in orbit mode shows its numbers.
let downAt = null;
canvas.addEventListener('pointerdown', (e) => { downAt = [e.clientX, e.clientY]; });
canvas.addEventListener('click', (event) => {
  if (state.tool !== 'orbit' || !state.lines || !state.lines.visible || !downAt) return;
  if (Math.hypot(event.clientX - downAt[0], event.clientY - downAt[1]) > 4) return;
  const ray = rayAt(event);
  ray.params.Line.threshold = state.diag * 0.004;
  const hit = ray.intersectObject(state.lines)[0];
  const info = $('info');
  if (!hit) { info.textContent = ''; return; }
  const L = state.data.lines, i = state.lineOfSegment[Math.floor(hit.index / 2)];
  const parts = [`fascicle ${L.index[i]}`, `length ${L.length_mm[i].toFixed(1)} mm`];
  if (L.muscle_length_mm) parts.push(`muscle ${L.muscle_length_mm[i].toFixed(1)} mm`);
  parts.push(`pennation ${L.pennation_deg[i].toFixed(1)}°`, TERMINATIONS[L.termination[i]]);
  if (L.head[i]) parts.push(REGION_NAMES[L.head[i]]);
  info.textContent = parts.join(' · ');
});

function setTool(tool) {
  state.tool = tool;
  for (const b of document.querySelectorAll('#toolButtons button')) b.classList.toggle('on', b.dataset.tool === tool);
  controls.mouseButtons.LEFT = tool === 'orbit' ? THREE.MOUSE.ROTATE : -1;
  canvas.style.cursor = tool === 'orbit' ? 'grab' : 'crosshair';
}
function setRegion(r) {
  state.region = r;
  for (const b of document.querySelectorAll('#regionButtons button')) b.classList.toggle('on', Number(b.dataset.region) === r);
}

// ---------------------------------------------------------------- saving and running
async function post(path, body) {
  const r = await fetch(path, { method: 'POST', body });
  const text = await r.text();
  if (!r.ok) throw new Error(text);
  return JSON.parse(text);
}
function log(lines) { const l = $('log'); l.textContent = lines.join('\n'); l.scrollTop = l.scrollHeight; }
async function save() {
  try {
    const saved = await post('save', state.regions);
    $('command').textContent = saved.command;
    log([`saved ${saved.surface}`, ...saved.regions.regions.map((r) => `${r.group}: ${r.faces} faces, ${r.area.toFixed(1)} mm²`)]);
    return true;
  } catch (e) { log([`save failed: ${e.message}`]); return false; }
}
async function run() {
  if (!(await save())) return;
  try {
    let status = await post('run', '');
    $('run').disabled = true;
    while (status.running) {
      log(status.lines);
      await new Promise((ok) => setTimeout(ok, 400));
      status = await (await fetch('status')).json();
    }
    log(status.lines);
    if (status.exit_code === 0) {
      showScene(await fetchScene(), true);
      log([...status.lines, `showing ${status.outdir}`]);
    }
  } catch (e) { log([`run failed: ${e.message}`]); }
  $('run').disabled = false;
}

// ---------------------------------------------------------------- controls
for (let r = 1; r <= INSERTION; r++) {
  $('regionButtons').append(el('button', { dataset: { region: r }, onclick: () => setRegion(r) },
    el('span', { className: 'swatch', style: `background:${css(REGION_COLORS[r])}` }), REGION_NAMES[r]));
}
$('regionButtons').append(el('button', { dataset: { region: FREE }, onclick: () => setRegion(FREE) }, 'free'));
for (const b of document.querySelectorAll('#toolButtons button')) b.onclick = () => setTool(b.dataset.tool);
for (const b of document.querySelectorAll('[data-view]')) b.onclick = () => look(b.dataset.view);
$('colorBy').onchange = colorLines;
for (const id of ['showLines', 'showSurface', 'showTendon', 'showTracts', 'showSheets', 'opacity']) $(id).oninput = applyVisibility;
for (const id of ['clip', 'clipAxis', 'clipAt']) $(id).oninput = applyClip;
$('grow').onclick = () => growShrink(true);
$('shrink').onclick = () => growShrink(false);
$('undo').onclick = () => { if (state.undo.length) { state.regions = state.undo.pop(); paintColors(); } };
$('screenshot').onclick = () => {
  renderer.render(scene3, camera);
  const a = el('a', { href: canvas.toDataURL('image/png'), download: `${state.data.title}-view.png` });
  a.click();
};
$('loadLines').onclick = async () => {
  try { showScene(await fetchScene(Math.max(0, Number($('lineCount').value) || 0)), true); } catch (e) { log([e.message]); }
};
$('save').onclick = save;
$('run').onclick = run;
if (offline) {
  for (const id of ['save', 'run', 'loadLines']) { $(id).disabled = true; $(id).title = 'open the run with fascicle view to save and run'; }
}
setRegion(1);
setTool('orbit');

resize();
fetchScene().then((data) => {
  showScene(data, false);
  requestAnimationFrame(() => requestAnimationFrame(() => {
    state.readyMs = performance.now(); // since the navigation started
    document.body.dataset.ready = '1';
  }));
}).catch((e) => {
  log([`cannot load the scene: ${e.message}`]);
  document.body.dataset.ready = 'error';
});
