// The script of `quadnav view` (docs/view.md), inlined into the page with the run's data (the JSON
// of apps/quadnav/view.cpp) and three.js. It only draws: every number it shows was computed by
// quadnav from the log. Frames: the log's NED room frame (x north, y east, z down) is drawn inside
// one group turned so that up is up: a point (x, y, z) of the log is at (x, -z, y) in three.js's
// world (y up). For the browser test, document.body carries the state it draws (data-t, data-frame,
// data-vehicle-ned, data-vehicle-px, data-view-projection, data-canvas-rect, data-ready).

const D = JSON.parse(document.getElementById("quadnav-data").textContent);
const body = document.body;
const T = D.t;
const N = D.n;

const COLOR = {
  hub: "#ff2a00",        // the estimate's vehicle (its centre, drawn on top: the test looks for it)
  arm: "#39424b",
  front: "#f59f00",      // rotor 1's arm and the nose
  rotor: "#7d8a96",
  ghost: "#1c7ed6",      // the truth
  estTrack: "#e8590c",
  truthTrack: "#1c7ed6",
  ellipsoid: "#7048e8",
  ray: "#2b8a3e",
  axis: "#98a2ad",       // where a ranger's axis meets the room
  room: "#46515c",
  floor: "#eef1f4",
  grid: "#d3d9df",
  error: "#1c7ed6",
  band: "rgba(224, 49, 49, 0.16)",
  bandEdge: "rgba(224, 49, 49, 0.55)",
  invalid: "rgba(134, 142, 150, 0.16)",
};
body.dataset.vehicleColor = COLOR.hub;

// ---------------------------------------------------------------------------------------------
// Text: title, files, legend, notes.

function text(el, s) { el.textContent = s; return el; }
function add(parent, tag, cls) { const e = document.createElement(tag); if (cls) e.className = cls; parent.appendChild(e); return e; }

text(document.getElementById("title"), `quadnav view: ${D.title}`);
text(document.getElementById("files"),
  [["estimate", D.files.estimate], ["truth", D.files.truth], ["sensors", D.files.sensors], ["metadata", D.files.meta]]
    .filter(([, f]) => f).map(([k, f]) => `${k}: ${f}`).join(" · "));
const notes = document.getElementById("notes");
for (const n of D.notes) text(add(notes, "li"), n);
text(add(notes, "li"), `Room ${D.room.x} × ${D.room.y} × ${D.room.z} m from ${D.room.from}; drawn in the NED room frame ` +
  "(x north, y east) with up = −z (the log's z points down). The quadrotor is drawn at App. A-1's arm length " +
  `(${D.arm_length_m} m), rotor 1 (front, +x body) in amber; the close-up follows it from the main view's direction.`);

function legendItem(color, label, dot) {
  const row = add(document.getElementById("legend"), "div");
  const swatch = add(row, "i", dot ? "dot" : "");
  if (dot) swatch.style.background = color; else swatch.style.borderColor = color;
  row.appendChild(document.createTextNode(label));
}

// ---------------------------------------------------------------------------------------------
// Time.

let frame = 0;
const slider = document.getElementById("slider");
slider.max = String(N - 1);

function frameAt(t) {  // the frame nearest to t
  let lo = 0, hi = N - 1;
  while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (T[mid] <= t) lo = mid; else hi = mid; }
  return Math.abs(T[hi] - t) < Math.abs(t - T[lo]) ? hi : lo;
}
function frameAtOrBefore(t) {
  let lo = 0, hi = N - 1;
  if (t >= T[hi]) return hi;
  while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (T[mid] <= t) lo = mid; else hi = mid; }
  return lo;
}
function vec3(a, i) { return [a[3 * i], a[3 * i + 1], a[3 * i + 2]]; }
function finite3(v) { return v.every(Number.isFinite); }

// ---------------------------------------------------------------------------------------------
// Error plots (2-D canvas, drawn here, no library).

const plotsEl = document.getElementById("plots");
const plots = [];

function niceStep(range, target) {
  const raw = range / target, p = Math.pow(10, Math.floor(Math.log10(raw))), f = raw / p;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * p;
}
function quantile(values, q) {
  const v = values.filter(Number.isFinite).sort((a, b) => a - b);
  return v.length ? v[Math.min(v.length - 1, Math.floor(q * (v.length - 1)))] : NaN;
}

// One canvas of three panels: error e (flat, 3 per frame) with +-k sigma (flat), shaded where invalid.
function makePlot(title, labels, unit, e, sigma, k, validIndex) {
  const canvas = add(plotsEl, "canvas");
  const plot = { canvas, title, labels, unit, e, sigma, k, validIndex, cache: null, panels: [] };
  plots.push(plot);
  canvas.addEventListener("pointerdown", (ev) => {
    canvas.setPointerCapture(ev.pointerId);
    seekFromPlot(plot, ev);
  });
  canvas.addEventListener("pointermove", (ev) => { if (ev.buttons & 1) seekFromPlot(plot, ev); });
  return plot;
}

function seekFromPlot(plot, ev) {
  const r = plot.canvas.getBoundingClientRect(), p = plot.panels[0];
  if (!p) return;
  const t = T[0] + (ev.clientX - r.left - p.x) / p.w * (T[N - 1] - T[0]);
  pause();
  setFrame(frameAt(Math.min(T[N - 1], Math.max(T[0], t))), true);
}

function drawPlotStatic(plot) {
  const dpr = window.devicePixelRatio || 1;
  const W = plot.canvas.clientWidth, H = plot.canvas.clientHeight;
  if (W === 0 || H === 0) return;
  const cache = document.createElement("canvas");
  cache.width = Math.round(W * dpr); cache.height = Math.round(H * dpr);
  const g = cache.getContext("2d");
  g.scale(dpr, dpr);
  g.fillStyle = "#fff"; g.fillRect(0, 0, W, H);
  g.font = "12px 'DejaVu Sans', Arial, sans-serif";
  g.fillStyle = "#1d232a"; g.textBaseline = "top";
  g.fillText(`${plot.title}: error (blue), ±${plot.k}σ (red band)`, 10, 6);
  const left = 64, right = 12, top = 26, bottom = 26, gap = 16;
  const ph = (H - top - bottom - 2 * gap) / 3, pw = W - left - right;
  const t0 = T[0], t1 = T[N - 1] > T[0] ? T[N - 1] : T[0] + 1;
  const X = (t) => left + (t - t0) / (t1 - t0) * pw;
  plot.panels = [];
  for (let c = 0; c < 3; c++) {
    const y0 = top + c * (ph + gap);
    const e = [], s = [];
    for (let i = 0; i < N; i++) { e.push(plot.e[3 * i + c]); s.push(plot.k * plot.sigma[3 * i + c]); }
    // Robust limits: a few corrupted or diverged rows must not flatten the panel.
    const lim = Math.max(1e-6, 1.15 * quantile(e.map(Math.abs).concat(s), 0.99));
    const Y = (v) => y0 + ph / 2 - Math.max(-1.08, Math.min(1.08, v / lim)) * ph / 2;
    plot.panels.push({ x: left, y: y0, w: pw, h: ph, X });
    g.save();
    g.beginPath(); g.rect(left, y0, pw, ph); g.clip();
    // Invalid intervals of the state group (estimate.csv's <group>_valid = 0).
    if (D.valid && plot.validIndex !== null) {
      g.fillStyle = COLOR.invalid;
      for (let i = 0; i < N - 1; i++) {
        if (D.valid[2 * i + plot.validIndex] === 0) g.fillRect(X(T[i]), y0, Math.max(1, X(T[i + 1]) - X(T[i])), ph);
      }
    }
    // +-k sigma band.
    g.fillStyle = COLOR.band;
    g.beginPath();
    let started = false;
    const upper = [];
    for (let i = 0; i < N; i++) {
      if (!Number.isFinite(s[i])) continue;
      upper.push(i);
      if (!started) { g.moveTo(X(T[i]), Y(s[i])); started = true; } else g.lineTo(X(T[i]), Y(s[i]));
    }
    for (let j = upper.length - 1; j >= 0; j--) g.lineTo(X(T[upper[j]]), Y(-s[upper[j]]));
    g.closePath(); g.fill();
    g.strokeStyle = COLOR.bandEdge; g.lineWidth = 0.8;
    for (const sign of [1, -1]) {
      g.beginPath(); started = false;
      for (const i of upper) { if (!started) { g.moveTo(X(T[i]), Y(sign * s[i])); started = true; } else g.lineTo(X(T[i]), Y(sign * s[i])); }
      g.stroke();
    }
    // Zero and the error.
    g.strokeStyle = "#adb5bd"; g.lineWidth = 1;
    g.beginPath(); g.moveTo(left, Y(0)); g.lineTo(left + pw, Y(0)); g.stroke();
    g.strokeStyle = COLOR.error; g.lineWidth = 1.3;
    g.beginPath(); started = false;
    for (let i = 0; i < N; i++) {
      if (!Number.isFinite(e[i])) { started = false; continue; }
      if (!started) { g.moveTo(X(T[i]), Y(e[i])); started = true; } else g.lineTo(X(T[i]), Y(e[i]));
    }
    g.stroke();
    g.restore();
    // Frame, ticks, labels.
    g.strokeStyle = "#868e96"; g.lineWidth = 1; g.strokeRect(left, y0, pw, ph);
    g.fillStyle = "#495057"; g.textBaseline = "middle"; g.textAlign = "right";
    const step = niceStep(2 * lim, 4);
    for (let v = -Math.floor(lim / step) * step; v <= lim + 1e-12; v += step) {
      g.fillText(Math.abs(v) < step / 1e6 ? "0" : v.toPrecision(2).replace(/\.?0+$/, "").replace(/\.?0+e/, "e"), left - 5, Y(v));
      g.beginPath(); g.moveTo(left - 3, Y(v)); g.lineTo(left, Y(v)); g.stroke();
    }
    g.save(); g.translate(14, y0 + ph / 2); g.rotate(-Math.PI / 2); g.textAlign = "center";
    g.fillText(`${plot.labels[c]} [${plot.unit}]`, 0, 0); g.restore();
  }
  g.textAlign = "center"; g.textBaseline = "top"; g.fillStyle = "#495057";
  const tstep = niceStep(t1 - t0, 8), yb = top + 3 * ph + 2 * gap;
  for (let t = Math.ceil(t0 / tstep) * tstep; t <= t1 + 1e-9; t += tstep) {
    g.fillText(String(+t.toFixed(6)), X(t), yb + 4);
  }
  g.fillText("t [s]", left + pw / 2, yb + 14 > H - 12 ? H - 12 : yb + 14);
  plot.cache = cache;
}

function drawPlot(plot) {
  const dpr = window.devicePixelRatio || 1;
  const W = plot.canvas.clientWidth, H = plot.canvas.clientHeight;
  if (plot.canvas.width !== Math.round(W * dpr) || plot.canvas.height !== Math.round(H * dpr) || !plot.cache) {
    plot.canvas.width = Math.round(W * dpr); plot.canvas.height = Math.round(H * dpr);
    drawPlotStatic(plot);
  }
  if (!plot.cache) return;
  const g = plot.canvas.getContext("2d");
  g.setTransform(1, 0, 0, 1, 0, 0);
  g.drawImage(plot.cache, 0, 0);
  g.scale(dpr, dpr);
  const p = plot.panels[0];
  if (!p) return;
  const x = p.X(T[frame]);
  g.strokeStyle = "#212529"; g.lineWidth = 1;
  for (const q of plot.panels) { g.beginPath(); g.moveTo(x, q.y); g.lineTo(x, q.y + q.h); g.stroke(); }
}

if (D.errors && D.errors.p && D.sigma_p) {
  makePlot("Position", ["x", "y", "z"], "m", D.errors.p, D.sigma_p, 3, 0);
}
if (D.errors && D.errors.att_deg) {
  makePlot("Attitude", ["φ", "θ", "ψ"], "deg", D.errors.att_deg, D.errors.sigma_att_deg, 3, 1);
}
if (plots.length === 0) {
  text(add(plotsEl, "div", "empty"), D.errors ? "The estimate has no σ columns: no error plots." :
    "No error plots: they need an estimate and a truth or reference to compare it with.");
}

// ---------------------------------------------------------------------------------------------
// The 3-D view.

const sceneEl = document.getElementById("scene");
let view = null;  // {draw(frame), render()}

async function loadThree() {
  const source = document.getElementById("three-module").textContent;
  const url = URL.createObjectURL(new Blob([source], { type: "text/javascript" }));
  try { return await import(url); } finally { URL.revokeObjectURL(url); }
}

// The page's one WebGL context (null without WebGL: then only the plots are drawn).
function webglContext() {
  try {
    const canvas = document.createElement("canvas");
    const gl = canvas.getContext("webgl2", { antialias: true, preserveDrawingBuffer: true });
    return gl ? { canvas, gl } : null;
  } catch (e) {
    return null;
  }
}

function makeView(THREE, ctx) {
  const renderer = new THREE.WebGLRenderer({ canvas: ctx.canvas, context: ctx.gl, antialias: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.autoClear = false;
  sceneEl.insertBefore(renderer.domElement, sceneEl.firstChild);
  const insetEl = document.getElementById("inset");
  const scene = new THREE.Scene();  // no background: render() clears the main view and the close-up
  scene.add(new THREE.AmbientLight(0xffffff, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 2.0);
  sun.position.set(-2, 6, -3);
  scene.add(sun);
  const ned = new THREE.Group();  // the log's NED room frame: (x, y, z) is at (x, -z, y) in the world
  ned.rotation.x = Math.PI / 2;
  scene.add(ned);
  const R = D.room;

  // The room: its edges, the floor with a 0.5-m grid, the axes at the origin corner.
  const box = new THREE.LineSegments(new THREE.EdgesGeometry(new THREE.BoxGeometry(R.x, R.y, R.z)),
    new THREE.LineBasicMaterial({ color: COLOR.room }));
  box.position.set(R.x / 2, R.y / 2, -R.z / 2);
  ned.add(box);
  const floor = new THREE.Mesh(new THREE.PlaneGeometry(R.x, R.y),
    new THREE.MeshBasicMaterial({ color: COLOR.floor, side: THREE.DoubleSide }));
  floor.position.set(R.x / 2, R.y / 2, 0.002);
  ned.add(floor);
  const grid = [];
  for (let x = 0.5; x < R.x - 1e-9; x += 0.5) grid.push(x, 0, 0, x, R.y, 0);
  for (let y = 0.5; y < R.y - 1e-9; y += 0.5) grid.push(0, y, 0, R.x, y, 0);
  const gridGeom = new THREE.BufferGeometry();
  gridGeom.setAttribute("position", new THREE.Float32BufferAttribute(grid, 3));
  ned.add(new THREE.LineSegments(gridGeom, new THREE.LineBasicMaterial({ color: COLOR.grid })));
  const axisLen = 0.5;
  const axes = [[[1, 0, 0], "x north"], [[0, 1, 0], "y east"], [[0, 0, -1], "up (−z)"]];
  for (const [dir, label] of axes) {
    const d = new THREE.Vector3(...dir);
    ned.add(new THREE.ArrowHelper(d, new THREE.Vector3(0, 0, 0), axisLen, 0x343a40, 0.08, 0.04));
    const sprite = textSprite(THREE, label);
    sprite.position.copy(d.clone().multiplyScalar(axisLen + 0.18));
    ned.add(sprite);
  }

  // Tracks: the whole flight faint, the part flown so far solid.
  function track(flat, color) {
    const pts = [];
    let last = null;
    for (let i = 0; i < N; i++) {
      const v = vec3(flat, i);
      if (finite3(v)) last = v;
      pts.push(...(last || [NaN, NaN, NaN]));
    }
    const first = pts.findIndex(Number.isFinite);
    for (let i = 0; i < pts.length && first > 0; i++) if (!Number.isFinite(pts[i])) pts[i] = pts[first + (i % 3)];
    const geom = new THREE.BufferGeometry();
    geom.setAttribute("position", new THREE.Float32BufferAttribute(pts, 3));
    const all = new THREE.Line(geom, new THREE.LineBasicMaterial({ color, transparent: true, opacity: 0.3 }));
    const sofar = new THREE.Line(geom, new THREE.LineBasicMaterial({ color }));
    const group = new THREE.Group();
    group.add(all, sofar);
    ned.add(group);
    return { group, sofar };
  }
  const tracks = [];
  if (D.ghost) tracks.push(track(D.ghost.p, COLOR.truthTrack));
  if (D.vehicle === "estimate") tracks.push(track(D.p, COLOR.estTrack));  // an AHRS's is the truth's
  if (D.vehicle === "truth") tracks.push(track(D.p, COLOR.truthTrack));

  // The quadrotor in body axes (FRD: x front, y right, z down), rotors 1-4 front, right, rear, left.
  function quad(ghost) {
    const g = new THREE.Group();
    const L = D.arm_length_m, hubUp = -0.03;
    const mat = (color) => ghost
      ? new THREE.MeshBasicMaterial({ color: COLOR.ghost, transparent: true, opacity: 0.35, depthWrite: false })
      : new THREE.MeshLambertMaterial({ color });
    const arms = [[1, 0, COLOR.front], [0, 1, COLOR.arm], [-1, 0, COLOR.arm], [0, -1, COLOR.arm]];
    for (const [ax, ay, color] of arms) {
      const arm = new THREE.Mesh(new THREE.BoxGeometry(ax ? L : 0.014, ay ? L : 0.014, 0.014), mat(color));
      arm.position.set(ax * L / 2, ay * L / 2, 0);
      g.add(arm);
      const rotor = new THREE.Mesh(new THREE.CylinderGeometry(0.085, 0.085, 0.004, 28).rotateX(Math.PI / 2),
        ghost ? mat() : new THREE.MeshLambertMaterial({ color: COLOR.rotor, transparent: true, opacity: 0.55, depthWrite: false }));
      rotor.position.set(ax * L, ay * L, hubUp);
      g.add(rotor);
      const post = new THREE.Mesh(new THREE.CylinderGeometry(0.008, 0.008, -hubUp, 8).rotateX(Math.PI / 2), mat(COLOR.arm));
      post.position.set(ax * L, ay * L, hubUp / 2);
      g.add(post);
    }
    const nose = new THREE.Mesh(new THREE.ConeGeometry(0.025, 0.07, 12).rotateZ(-Math.PI / 2), mat(COLOR.front));
    nose.position.set(L + 0.05, 0, 0);
    g.add(nose);
    // The centre: unlit, drawn after everything else and on top of it (the estimate's over the ghost's);
    // large in the room's view (layer 1), small in the close-up (layer 2).
    for (const [radius, layer] of [[ghost ? 0.035 : 0.05, 1], [ghost ? 0.012 : 0.018, 2]]) {
      const hub = new THREE.Mesh(new THREE.SphereGeometry(radius, 20, 12),
        new THREE.MeshBasicMaterial({ color: ghost ? COLOR.ghost : COLOR.hub, transparent: true,
          opacity: ghost ? 0.6 : 1, depthTest: false, depthWrite: false }));
      hub.renderOrder = ghost ? 9 : 10;
      hub.layers.set(layer);
      g.add(hub);
    }
    ned.add(g);
    return g;
  }
  const vehicle = quad(false);
  const ghost = D.ghost ? quad(true) : null;

  // The sigma ellipsoid: axis-aligned in the room frame (estimate.csv has no off-diagonal terms).
  let ellipsoid = null;
  if (D.sigma_p) {
    ellipsoid = new THREE.Group();
    ellipsoid.add(new THREE.Mesh(new THREE.SphereGeometry(1, 32, 16),
      new THREE.MeshBasicMaterial({ color: COLOR.ellipsoid, transparent: true, opacity: 0.2, depthWrite: false })));
    const ring = [];
    for (let i = 0; i <= 64; i++) { const a = i / 64 * 2 * Math.PI; ring.push(Math.cos(a), Math.sin(a), 0); }
    const ringGeom = new THREE.BufferGeometry();
    ringGeom.setAttribute("position", new THREE.Float32BufferAttribute(ring, 3));
    const ringMat = new THREE.LineBasicMaterial({ color: COLOR.ellipsoid });
    for (const rot of [[0, 0, 0], [Math.PI / 2, 0, 0], [0, Math.PI / 2, 0]]) {
      const l = new THREE.Line(ringGeom, ringMat);
      l.rotation.set(...rot);
      ellipsoid.add(l);
    }
    ned.add(ellipsoid);
  }

  // IR rays: the reading along the ranger's axis (solid, dot at its end); the axis to the room's
  // surface dashed, with a grey dot where it meets it.
  const rays = D.ir.map((s) => {
    const solidGeom = new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(), new THREE.Vector3()]);
    const dashGeom = new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(), new THREE.Vector3()]);
    const solid = new THREE.Line(solidGeom, new THREE.LineBasicMaterial({ color: COLOR.ray }));
    const dashed = new THREE.Line(dashGeom, new THREE.LineDashedMaterial({ color: COLOR.axis, dashSize: 0.06, gapSize: 0.05 }));
    const end = new THREE.Mesh(new THREE.SphereGeometry(0.028, 12, 8), new THREE.MeshBasicMaterial({ color: COLOR.ray }));
    const wall = new THREE.Mesh(new THREE.SphereGeometry(0.02, 12, 8), new THREE.MeshBasicMaterial({ color: COLOR.axis }));
    const label = textSprite(THREE, s.name, 0.06);
    const group = new THREE.Group();
    group.add(dashed, solid, end, wall, label);
    ned.add(group);
    return { s, solid, dashed, end, wall, label, group };
  });

  // Camera: turns about a target (the room's centre), y up; from the south-west corner, above, as
  // close as the whole room allows. The close-up looks at the vehicle from the same direction.
  const camera = new THREE.PerspectiveCamera(40, 1, 0.02, 200);
  const closeCam = new THREE.PerspectiveCamera(40, 1, 0.02, 50);
  camera.layers.enable(1);
  closeCam.layers.enable(2);
  const home = { target: new THREE.Vector3(R.x / 2, R.z / 2, R.y / 2), az: Math.PI + 0.62, el: 0.45, dist: 0 };
  const cam = { target: home.target.clone(), az: home.az, el: home.el, dist: 0 };
  const corners = [];
  for (const x of [0, R.x]) for (const y of [0, R.y]) for (const z of [0, -R.z]) corners.push(new THREE.Vector3(x, -z, y));
  function direction(c) {
    return new THREE.Vector3(Math.cos(c.el) * Math.cos(c.az), Math.sin(c.el), Math.cos(c.el) * Math.sin(c.az));
  }
  function aim(camObj, target, dist, dir) {
    camObj.position.copy(target).addScaledVector(dir, dist);
    camObj.up.set(0, 1, 0);
    camObj.lookAt(target);
    camObj.updateMatrixWorld();
  }
  function fitDistance() {  // the nearest distance at which every corner of the room is in view
    let lo = 0.5, hi = 100;
    for (let k = 0; k < 40; k++) {
      const d = (lo + hi) / 2;
      aim(camera, home.target, d, direction(home));
      camera.updateProjectionMatrix();
      const fits = corners.every((c) => { const p = c.clone().project(camera); return Math.abs(p.x) < 0.94 && Math.abs(p.y) < 0.92 && p.z < 1; });
      if (fits) hi = d; else lo = d;
    }
    return hi;
  }
  function placeCamera() {
    if (!cam.dist) { home.dist = fitDistance(); cam.dist = home.dist; }
    aim(camera, cam.target, cam.dist, direction(cam));
  }
  const canvas = renderer.domElement;
  let drag = null;
  canvas.addEventListener("pointerdown", (e) => { drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2 }; canvas.setPointerCapture(e.pointerId); });
  canvas.addEventListener("pointerup", () => { drag = null; });
  canvas.addEventListener("contextmenu", (e) => e.preventDefault());
  canvas.addEventListener("pointermove", (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    if (drag.pan) {
      const right = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 0);
      const up = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 1);
      const s = cam.dist * 0.0015;
      cam.target.addScaledVector(right, -dx * s).addScaledVector(up, dy * s);
    } else {
      cam.az += dx * 0.008;
      cam.el = Math.max(-0.2, Math.min(1.55, cam.el + dy * 0.008));
    }
    render();
  });
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    cam.dist = Math.max(0.5, Math.min(60, cam.dist * Math.exp(e.deltaY * 0.001)));
    render();
  }, { passive: false });
  canvas.addEventListener("dblclick", () => { Object.assign(cam, { target: home.target.clone(), az: home.az, el: home.el, dist: 0 }); render(); });

  function resize() {
    const w = sceneEl.clientWidth, h = sceneEl.clientHeight;
    if (w === 0 || h === 0) return;
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  }

  const tmp = { q: new THREE.Quaternion(), o: new THREE.Vector3(), d: new THREE.Vector3(), a: new THREE.Vector3(),
    b: new THREE.Vector3() };
  function pose(obj, p, q) {
    obj.position.set(p[0], p[1], p[2]);
    obj.quaternion.set(q[1], q[2], q[3], q[0]).normalize();  // the log's (w, x, y, z) of R_ned_body
  }
  function setLine(line, a, b) {
    const pos = line.geometry.attributes.position;
    pos.setXYZ(0, a.x, a.y, a.z); pos.setXYZ(1, b.x, b.y, b.z); pos.needsUpdate = true;
    line.geometry.computeBoundingSphere();
  }

  function draw(i) {
    const p = vec3(D.p, i), q = [D.q[4 * i], D.q[4 * i + 1], D.q[4 * i + 2], D.q[4 * i + 3]];
    pose(vehicle, p, q);
    if (ghost) {
      const gp = vec3(D.ghost.p, i), gq = [D.ghost.q[4 * i], D.ghost.q[4 * i + 1], D.ghost.q[4 * i + 2], D.ghost.q[4 * i + 3]];
      ghost.visible = showGhost.checked && gq.every(Number.isFinite);
      if (ghost.visible) pose(ghost, finite3(gp) ? gp : p, gq);
    }
    if (ellipsoid) {
      const s = vec3(D.sigma_p, i), k = Number(ksigma.value);
      ellipsoid.visible = finite3(s);
      if (ellipsoid.visible) {
        ellipsoid.position.set(p[0], p[1], p[2]);
        ellipsoid.scale.set(Math.max(1e-4, k * s[0]), Math.max(1e-4, k * s[1]), Math.max(1e-4, k * s[2]));
      }
    }
    tmp.q.set(q[1], q[2], q[3], q[0]).normalize();
    for (const r of rays) {
      r.group.visible = showRays.checked;
      const range = r.s.range[i], wall = r.s.wall[i];
      tmp.o.set(...r.s.offset).applyQuaternion(tmp.q).add(new THREE.Vector3(p[0], p[1], p[2]));
      tmp.d.set(...r.s.axis).applyQuaternion(tmp.q);
      const hasWall = Number.isFinite(wall) && wall > 0, hasRange = Number.isFinite(range);
      r.dashed.visible = hasWall; r.wall.visible = hasWall;
      if (hasWall) {
        tmp.b.copy(tmp.o).addScaledVector(tmp.d, wall);
        setLine(r.dashed, tmp.o, tmp.b); r.dashed.computeLineDistances();
        r.wall.position.copy(tmp.b);
      }
      r.solid.visible = hasRange; r.end.visible = hasRange;
      if (hasRange) {
        tmp.a.copy(tmp.o).addScaledVector(tmp.d, range);
        setLine(r.solid, tmp.o, tmp.a);
        r.end.position.copy(tmp.a);
      }
      r.label.position.copy(tmp.o).addScaledVector(tmp.d, 0.36);
    }
    for (const t of tracks) {
      t.group.visible = showTracks.checked;
      t.sofar.geometry.setDrawRange(0, i + 1);
    }
  }

  function render() {
    resize();
    placeCamera();
    const w = sceneEl.clientWidth, h = sceneEl.clientHeight;
    renderer.setScissorTest(false);
    renderer.setViewport(0, 0, w, h);
    renderer.setClearColor(0xfbfcfd);
    renderer.clear();
    renderer.render(scene, camera);
    // The close-up (bottom right, the #inset frame): the vehicle from 1.1 m, the main view's direction.
    const r = insetEl.getBoundingClientRect(), s = sceneEl.getBoundingClientRect();
    if (r.width > 0) {
      const x = r.left - s.left, y = s.bottom - r.bottom;
      renderer.setViewport(x, y, r.width, r.height);
      renderer.setScissor(x, y, r.width, r.height);
      renderer.setScissorTest(true);
      renderer.setClearColor(0xffffff);
      renderer.clear();
      closeCam.aspect = r.width / r.height;
      closeCam.updateProjectionMatrix();
      aim(closeCam, vehicle.getWorldPosition(new THREE.Vector3()), 1.1, direction(cam));
      renderer.render(scene, closeCam);
      renderer.setScissorTest(false);
    }
    publish();
  }

  // The state drawn, for the browser test (docs/view.md, "The test").
  function publish() {
    const vp = new THREE.Matrix4().multiplyMatrices(camera.projectionMatrix, camera.matrixWorldInverse);
    body.dataset.viewProjection = vp.elements.map((v) => v.toPrecision(10)).join(",");
    const r = canvas.getBoundingClientRect();
    body.dataset.canvasRect = [r.left, r.top, r.width, r.height].map((v) => v.toFixed(2)).join(",");
    const w = vehicle.getWorldPosition(new THREE.Vector3()).project(camera);
    body.dataset.vehiclePx = [r.left + (w.x + 1) / 2 * r.width, r.top + (1 - w.y) / 2 * r.height].map((v) => v.toFixed(2)).join(",");
  }

  return { draw, render };
}

function textSprite(THREE, label, height = 0.14) {
  const c = document.createElement("canvas"), g = c.getContext("2d"), px = 48;
  g.font = `${px}px 'DejaVu Sans', Arial, sans-serif`;
  c.width = Math.ceil(g.measureText(label).width) + 16; c.height = px + 16;
  g.font = `${px}px 'DejaVu Sans', Arial, sans-serif`;
  g.fillStyle = "#343a40"; g.textBaseline = "middle"; g.fillText(label, 8, c.height / 2);
  const tex = new THREE.CanvasTexture(c);
  tex.colorSpace = THREE.SRGBColorSpace;
  const s = new THREE.Sprite(new THREE.SpriteMaterial({ map: tex, depthWrite: false, transparent: true }));
  s.scale.set(height * c.width / c.height, height, 1);
  return s;
}

// ---------------------------------------------------------------------------------------------
// Controls, the readout, and the frame.

const playBtn = document.getElementById("play");
const speed = document.getElementById("speed");
const ksigma = document.getElementById("ksigma");
const showRays = document.getElementById("show-rays");
const showGhost = document.getElementById("show-ghost");
const showTracks = document.getElementById("show-tracks");
if (!D.ir.length) showRays.parentElement.style.display = "none";
if (!D.ghost) showGhost.parentElement.style.display = "none";
if (!D.sigma_p) ksigma.parentElement.style.display = "none";
const readout = document.getElementById("readout");
const timeEl = document.getElementById("time");

function fmt(v, d) { return Number.isFinite(v) ? (v >= 0 ? " " : "") + v.toFixed(d) : "   —"; }
function eulerDeg(q) {  // 3-2-1 angles of the quaternion (w, x, y, z) of R_ned_body, for the readout
  const [w, x, y, z] = q, k = 180 / Math.PI;
  return [Math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)) * k,
    Math.asin(Math.max(-1, Math.min(1, 2 * (w * y - z * x)))) * k,
    Math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)) * k];
}

function updateReadout(i) {
  const p = vec3(D.p, i), q = D.q.slice(4 * i, 4 * i + 4);
  const lines = [`${D.vehicle.split(" ")[0].padEnd(10)} x ${fmt(p[0], 3)}  y ${fmt(p[1], 3)}  z ${fmt(p[2], 3)} m`];
  const a = eulerDeg(q);
  lines.push(`${"".padEnd(10)} φ ${fmt(a[0], 1)}  θ ${fmt(a[1], 1)}  ψ ${fmt(a[2], 1)} deg`);
  if (D.ghost) {
    const g = vec3(D.ghost.p, i), ga = eulerDeg(D.ghost.q.slice(4 * i, 4 * i + 4));
    lines.push(`${"truth".padEnd(10)} x ${fmt(g[0], 3)}  y ${fmt(g[1], 3)}  z ${fmt(g[2], 3)} m`);
    lines.push(`${"".padEnd(10)} φ ${fmt(ga[0], 1)}  θ ${fmt(ga[1], 1)}  ψ ${fmt(ga[2], 1)} deg`);
  }
  if (D.sigma_p) {
    const s = vec3(D.sigma_p, i);
    lines.push(`${"σ".padEnd(10)} x ${fmt(s[0], 3)}  y ${fmt(s[1], 3)}  z ${fmt(s[2], 3)} m`);
  }
  if (D.ir.length) {
    lines.push("IR " + D.ir.map((s) => `${s.name} ${Number.isFinite(s.range[i]) ? s.range[i].toFixed(2) : "—"}`).join("  ") + " m");
  }
  readout.textContent = lines.join("\n");
  timeEl.textContent = `t = ${T[i].toFixed(2)} s / ${T[N - 1].toFixed(2)} s`;
}

function setFrame(i, fromUser) {
  frame = Math.max(0, Math.min(N - 1, i));
  slider.value = String(frame);
  updateReadout(frame);
  for (const p of plots) drawPlot(p);
  if (view) { view.draw(frame); view.render(); }
  body.dataset.frame = String(frame);
  body.dataset.t = String(T[frame]);
  body.dataset.vehicleNed = vec3(D.p, frame).join(",");
  if (fromUser) history.replaceState(null, "", `#t=${T[frame]}`);
}

let playing = false, simT = 0, lastWall = 0;
function pause() { playing = false; playBtn.textContent = "▶ play"; }
function tick(now) {
  if (!playing) return;
  simT += (now - lastWall) / 1000 * Number(speed.value);
  lastWall = now;
  if (simT >= T[N - 1]) { setFrame(N - 1, true); pause(); return; }
  const i = frameAtOrBefore(simT);
  if (i !== frame) setFrame(i, false);
  requestAnimationFrame(tick);
}
playBtn.addEventListener("click", () => {
  if (playing) { pause(); setFrame(frame, true); return; }
  if (frame >= N - 1) setFrame(0, false);
  playing = true; playBtn.textContent = "❚❚ pause"; simT = T[frame]; lastWall = performance.now();
  requestAnimationFrame(tick);
});
slider.addEventListener("input", () => { pause(); setFrame(Number(slider.value), true); });
for (const el of [ksigma, showRays, showGhost, showTracks]) el.addEventListener("change", () => setFrame(frame, false));
document.addEventListener("keydown", (e) => {
  if (e.target instanceof HTMLSelectElement) return;
  if (e.key === " ") { e.preventDefault(); playBtn.click(); }
  if (e.key === "ArrowRight" || e.key === "ArrowLeft") {
    e.preventDefault(); pause(); setFrame(frame + (e.key === "ArrowRight" ? 1 : -1), true);
  }
});

function hashTime() {
  const m = /(?:^#|&)t=([-+0-9.eE]+)/.exec(location.hash);
  return m && Number.isFinite(Number(m[1])) ? Number(m[1]) : null;
}
window.addEventListener("hashchange", () => { const t = hashTime(); if (t !== null) { pause(); setFrame(frameAt(t), false); } });
window.addEventListener("resize", () => { for (const p of plots) p.cache = null; setFrame(frame, false); });

// Legend of what is drawn.
legendItem(COLOR.hub, D.vehicle, true);
if (D.ghost) legendItem(COLOR.ghost, "truth (ghost)", true);
if (D.vehicle === "estimate") legendItem(COLOR.estTrack, "estimate track");
if (D.ghost || D.vehicle === "truth") legendItem(COLOR.truthTrack, "truth track");
if (D.sigma_p) legendItem(COLOR.ellipsoid, "position σ ellipsoid (axis-aligned)", true);
if (D.ir.length) { legendItem(COLOR.ray, "IR reading"); legendItem(COLOR.axis, "ranger axis to the room", true); }

// Start: the 3-D view if this browser has WebGL, then the frame of the URL's #t=.
const context = webglContext();
if (context) {
  try {
    view = makeView(await loadThree(), context);
  } catch (e) {
    console.error("quadnav view: the 3-D view failed:", e);
  }
}
if (!view) {
  document.getElementById("nowebgl").style.display = "flex";
  document.getElementById("inset").style.display = "none";
}
body.dataset.webgl = view ? "1" : "0";
const t0 = hashTime();
setFrame(t0 === null ? 0 : frameAt(t0), false);
body.dataset.ready = "1";
