// The page of one trajectory (written by `prsviz html`; docs/html.md). Everything it shows is
// in #prsviz-data: the parts' transforms and colours at every exported sample (the scene the
// wgpu frames draw), export's rows, the workspace map. It shows the sample nearest to the
// current time and interpolates nothing. window.prsviz is its scripting hook (the tests').

const data = JSON.parse(document.getElementById("prsviz-data").textContent);
const errors = [];
window.addEventListener("error", (e) => errors.push(String(e.message || e)));
window.addEventListener("unhandledrejection", (e) => errors.push(String(e.reason)));
document.addEventListener("securitypolicyviolation", (e) => errors.push(`refused by the page's policy: ${e.blockedURI}`));
const api = { ready: false, errors, renders: 0 };
window.prsviz = api;

const S = data.samples;
const N = S.t.length;
const duration = data.trajectory.duration;
const deg = (r) => (r * 180) / Math.PI;
const bytes = (b64) => Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
const transforms = new Float32Array(bytes(data.transforms).buffer);
const colours = bytes(data.colours);
const lut = bytes(data.colormap.lut);
const legColour = (i) => `rgb(${data.legs[i].join(",")})`;

function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "text") e.textContent = v;
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

// ---- Layout -------------------------------------------------------------------------------
const [W, H] = data.size;
document.title = data.title;
const canvas = el("canvas", { id: "view", width: W, height: H });
const bar = el("canvas", { id: "colour-bar", width: 74, height: H });
const play = el("button", { id: "play", type: "button", text: "▶ play" });
const loop = el("input", { id: "loop", type: "checkbox" });
loop.checked = true;
const speed = el("select", { id: "speed" });
for (const s of [0.25, 0.5, 1, 2, 4]) {
  const o = el("option", { value: s, text: `${s}×` });
  if (s === 1) o.selected = true;
  speed.append(o);
}
const scrub = el("input", { id: "scrub", type: "range", min: 0, max: duration, step: "any", value: 0 });
const clock = el("span", { id: "clock" });
const mapSize = 290;
const mapImg = el("img", { id: "map-image", alt: "workspace map", width: mapSize, height: mapSize,
  src: `data:image/png;base64,${data.map.png}` });
const mapCanvas = el("canvas", { id: "map", width: mapSize, height: mapSize });
const mapNote = el("p", { class: "note", id: "map-note" });
const readouts = el("table", { id: "readouts" });
// Three plots side by side under the 3D view, as wide as it and its colour bar.
const plotWidth = Math.max(200, Math.floor((W + 78 - 16) / 3));
const plots = ["ici", "tau", "h"].map((k) => el("canvas", { id: `plot-${k}`, width: plotWidth, height: 190 }));
const warning = el("p", { class: "warning", id: "warning" });

document.body.append(
  el("header", {},
    el("h1", { text: `${data.trajectory.name} on ${data.mechanism.name}` }),
    el("p", { text: data.trajectory.description +
      (data.ghost ? ` · in orange, the ghost: ${data.ghost} at the same pose` : "") })),
  el("main", {},
    el("section", { id: "left", style: `width:${W + 78}px` },
      el("div", { id: "stage", style: `width:${W + 78}px` }, canvas, bar),
      el("div", { id: "controls" }, play, el("label", {}, loop, " loop"),
        el("label", {}, "speed ", speed), scrub, clock),
      warning,
      el("div", { id: "legend" }, ...[0, 1, 2].map((i) => el("span", { style: `color:${legColour(i)}`, text: `━ leg ${i + 1}` })),
        el("span", { class: "note", text: "click a plot to jump there · space: play/pause · ← →: step" })),
      el("div", { id: "plots" }, ...plots)),
    el("aside", {},
      el("h2", { text: "Workspace map" }),
      el("div", { id: "map-wrap", style: `width:${mapSize}px;height:${mapSize}px` }, mapImg, mapCanvas),
      mapNote,
      el("h2", { text: "At this time" }),
      readouts)),
  el("footer", {},
    el("span", { text: `Made by prsviz ${data.version} from ${N} exported samples; the pose shown is the sample nearest the time. ` }),
    el("details", {}, el("summary", { text: "three.js licence (MIT)" }),
      el("pre", { text: document.getElementById("three-license").textContent }))));

mapNote.textContent = `Largest ICI over α and β ∈ ±${data.map.half_deg}° ` +
  (data.map.any_z ? "(vertical rails: any z)" : `at z = ${(data.map.z * 1e3).toFixed(1)} mm`) +
  ". Lavender: M_i ≤ 0; red: J near-singular; dark red: beyond det J = 0; grey: unreachable. " +
  (data.map.limits ? "Tan: a joint beyond its range; salmon: a drive beyond its force. " : "") +
  (data.map.parts ? "Raspberry: two parts meet. " : "") +
  "The line is the trajectory, the ring the pose; a click moves to the trajectory's pose nearest it.";

// ---- 3D ------------------------------------------------------------------------------------
const THREE = await import(URL.createObjectURL(
  new Blob([document.getElementById("three-source").textContent], { type: "text/javascript" })));

const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setSize(W, H, false);
renderer.outputColorSpace = THREE.SRGBColorSpace;
// The frames' tone curve (Narkowicz's ACES fit, shaders/mechanism.wgsl `tone_map`).
THREE.ShaderChunk.tonemapping_pars_fragment = THREE.ShaderChunk.tonemapping_pars_fragment.replace(
  "vec3 CustomToneMapping( vec3 color ) { return color; }",
  "vec3 CustomToneMapping( vec3 c ) { return clamp((c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14), 0.0, 1.0); }");
renderer.toneMapping = THREE.CustomToneMapping;
renderer.shadowMap.enabled = true;
renderer.shadowMap.type = THREE.PCFShadowMap;
const scene = new THREE.Scene();
const cam = data.camera;
const background = new THREE.Color().setRGB(...cam.background, THREE.LinearSRGBColorSpace);
scene.background = background;
const camera = cam.orthographic
  ? new THREE.OrthographicCamera(-cam.half_height * W / H, cam.half_height * W / H,
    cam.half_height, -cam.half_height, cam.near, cam.far)
  : new THREE.PerspectiveCamera(cam.fov_y_deg, W / H, cam.near, cam.far);
camera.up.set(0, 0, 1);
camera.position.set(...cam.eye);
const target = new THREE.Vector3(...cam.target);
camera.lookAt(target);

// The frames' lights (shaders/mechanism.wgsl `shade`): a hemisphere ambient, a key light that
// casts the shadows, a fill and a rim. three.js's diffuse is albedo/π × irradiance, so each
// intensity is the frames' × π. The parts are Lambertian: the frames' small specular is left
// out (three's Blinn–Phong, with its Fresnel term, brightens surfaces seen at a grazing angle).
const linear = (r, g, b) => new THREE.Color().setRGB(r, g, b, THREE.LinearSRGBColorSpace);
scene.add(new THREE.HemisphereLight(linear(0.55, 0.60, 0.68), linear(0.30, 0.28, 0.26), 0.35 * Math.PI));
const [floorZ, baseRadius, fadeDistance] = cam.floor;
function light(dir, colour, intensity, shadow) {
  const l = new THREE.DirectionalLight(colour, intensity * Math.PI);
  const d = new THREE.Vector3(...dir).normalize();
  l.position.copy(target).addScaledVector(d, 4 * fadeDistance);
  l.target.position.copy(target);
  if (shadow) {
    l.castShadow = true;
    l.shadow.mapSize.set(2048, 2048);
    const e = 2.5 * baseRadius + 0.5 * cam.half_height;
    Object.assign(l.shadow.camera, { left: -e, right: e, top: e, bottom: -e, near: 0.01, far: 8 * fadeDistance });
    l.shadow.bias = 0;
  }
  scene.add(l, l.target);
  return l;
}
light([-0.35, 0.75, 0.75], linear(1.0, 0.96, 0.90), 1.35, true);
light([0.90, 0.10, 0.35], linear(0.80, 0.88, 1.0), 0.45, false);
light([-0.26, -0.97, 0.45], linear(1, 1, 1), 0.30, false);

const geometries = {
  cylinder: new THREE.CylinderGeometry(1, 1, 1, 40, 1).rotateX(Math.PI / 2).translate(0, 0, 0.5),
  sphere: new THREE.SphereGeometry(1, 32, 16),
  cube: new THREE.BoxGeometry(2, 2, 2),
};
const srgb = (c) => new THREE.Color().setRGB(c[0] / 255, c[1] / 255, c[2] / 255, THREE.SRGBColorSpace);
const black = new THREE.MeshBasicMaterial({ color: 0x000000 });
// The floor as the frames draw it (`fs_floor`): a fine grid every half base radius and a
// coarse one every two, a contact shadow around the base, fading into the background.
function floorMaterial(colour) {
  return new THREE.ShaderMaterial({
    uniforms: { albedo: { value: srgb(colour) }, bg: { value: background }, radius: { value: baseRadius }, fade: { value: fadeDistance } },
    vertexShader: "varying vec3 w; void main() { vec4 p = modelMatrix * vec4(position, 1.0); w = p.xyz; gl_Position = projectionMatrix * viewMatrix * p; }",
    fragmentShader: `uniform vec3 albedo; uniform vec3 bg; uniform float radius; uniform float fade; varying vec3 w;
      void main() {
        vec2 p = w.xy / (0.5 * radius);
        vec2 fine = abs(fract(p - 0.5) - 0.5) / fwidth(p);
        vec2 cp = p / 4.0;
        vec2 coarse = abs(fract(cp - 0.5) - 0.5) / fwidth(cp);
        float line = 1.0 - min(min(fine.x, fine.y), 1.0);
        float coarseLine = 1.0 - min(min(coarse.x, coarse.y), 1.0);
        float r = length(w.xy) / radius;
        float occlusion = 1.0 - 0.25 * exp(-pow(max(r - 0.55, 0.0) / 0.45, 2.0));
        vec3 c = albedo * (0.92 - 0.10 * line - 0.16 * coarseLine) * occlusion * 1.05;
        c = mix(c, bg, smoothstep(0.35, 1.0, length(w.xy) / fade));
        gl_FragColor = vec4(c, 1.0);
        #include <colorspace_fragment>
      }`,
  });
}
const meshes = data.parts.map((p) => {
  const material = p.material === "ghost"
    ? new THREE.MeshLambertMaterial({ color: srgb(p.colour), transparent: true, opacity: 0.5, depthWrite: false })
    : p.material === "floor" ? floorMaterial(p.colour)
      : new THREE.MeshLambertMaterial({ color: srgb(p.colour) });
  const mesh = new THREE.Mesh(geometries[p.shape], material);
  mesh.matrixAutoUpdate = false;
  place(mesh, p.affine, 0);
  mesh.castShadow = p.material === "lit";
  mesh.receiveShadow = p.material === "lit";
  mesh.userData = { part: p, material };
  scene.add(mesh);
  return mesh;
});
const floor = meshes.find((m) => m.userData.part.material === "floor");
// The key light's shadows on the floor: a shadow-only plane just above it (the frames darken
// the floor to 0.58 in shadow).
const grid = new THREE.Mesh(new THREE.PlaneGeometry(4 * fadeDistance, 4 * fadeDistance),
  new THREE.ShadowMaterial({ opacity: 0.42, polygonOffset: true, polygonOffsetFactor: -2, polygonOffsetUnits: -8 }));
// Drawn in front of the floor it lies on by the depth offset (a depth buffer may have 16 bits).
grid.position.set(0, 0, floorZ);
grid.receiveShadow = true;
scene.add(grid);

function place(mesh, a, offset) {
  const m = a.subarray ? a.subarray(offset, offset + 12) : a;
  if (m.every((v) => v === 0)) {
    mesh.visible = false;
    return;
  }
  mesh.visible = true;
  mesh.matrix.set(m[0], m[3], m[6], m[9], m[1], m[4], m[7], m[10], m[2], m[5], m[8], m[11], 0, 0, 0, 1);
  mesh.matrixWorldNeedsUpdate = true;
}

// ---- Time ----------------------------------------------------------------------------------
let t = 0;
let shown = -1;
let playing = false;
let silhouette = false;

function nearest(time) {
  let lo = 0, hi = N - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (S.t[mid] <= time) lo = mid; else hi = mid;
  }
  return Math.abs(S.t[hi] - time) < Math.abs(time - S.t[lo]) ? hi : lo;
}

function showSample(k) {
  data.moving.forEach((part, j) => place(meshes[part], transforms, (k * data.moving.length + j) * 12));
  if (silhouette) for (const m of meshes) if (m.userData.part.material === "ghost") m.visible = false;
  data.coloured.forEach((part, j) => {
    const o = (k * data.coloured.length + j) * 3;
    if (!silhouette) meshes[part].material.color.copy(srgb(colours.subarray(o, o + 3)));
  });
  shown = k;
  renderer.render(scene, camera);
  api.renders += 1;
  updateReadouts(k);
  drawMapOverlay(k);
  drawPlotCursors();
  drawBar(k);
}

function setTime(time) {
  t = Math.min(Math.max(time, 0), duration);
  scrub.value = t;
  clock.textContent = `t = ${t.toFixed(3)} s`;
  const k = nearest(t);
  if (k !== shown) showSample(k);
  else drawPlotCursors();
}

function setPlaying(on) {
  playing = on;
  if (on && t >= duration && !loop.checked) setTime(0);
  play.textContent = on ? "‖ pause" : "▶ play";
  last = performance.now();
}

let last = performance.now();
function frame(now) {
  if (playing) {
    const dt = Math.min(0.1, (now - last) / 1000) * Number(speed.value);
    let next = t + dt;
    if (next > duration) {
      if (loop.checked) next -= duration;
      else { next = duration; setPlaying(false); }
    }
    setTime(next);
  }
  last = now;
  requestAnimationFrame(frame);
}

play.addEventListener("click", () => setPlaying(!playing));
scrub.addEventListener("input", () => { setPlaying(false); setTime(Number(scrub.value)); });
document.addEventListener("keydown", (e) => {
  // A focused button or field takes its own keys (space on the play button clicks it once).
  if (["BUTTON", "SELECT"].includes(e.target.tagName) || (e.target.tagName === "INPUT" && e.target.type !== "checkbox")) return;
  if (e.key === " ") { e.preventDefault(); setPlaying(!playing); }
  if (e.key === "ArrowRight") setTime(t + duration / 100);
  if (e.key === "ArrowLeft") setTime(t - duration / 100);
});

// ---- Readouts and warnings -----------------------------------------------------------------
function updateReadouts(k) {
  const leg = (f, digits) => [0, 1, 2].map((i) => `<td>${f(i).toFixed(digits)}</td>`).join("");
  readouts.innerHTML =
    `<tr><th></th>${[0, 1, 2].map((i) => `<th style="color:${legColour(i)}">leg ${i + 1}</th>`).join("")}</tr>` +
    `<tr><th>h (mm)</th>${leg((i) => S.h[i][k] * 1e3, 3)}</tr>` +
    `<tr><th>ICI</th>${leg((i) => S.ici[i][k], 4)}</tr>` +
    `<tr><th>M_i (kg)</th>${leg((i) => S.m[i][k], 5)}</tr>` +
    `<tr><th>τ (N)</th>${leg((i) => S.tau[i][k], 4)}</tr>` +
    `<tr><th colspan="4" class="pose">t = ${S.t[k].toFixed(3)} s · α = ${deg(S.alpha[k]).toFixed(2)}° · ` +
    `β = ${deg(S.beta[k]).toFixed(2)}° · z = ${(S.z[k] * 1e3).toFixed(2)} mm</th></tr>`;
  warning.textContent = data.warnings[k].length ? `⚠ ${data.warnings[k].join("; ")}` : "";
}

// ---- Colour bar ----------------------------------------------------------------------------
function drawBar(k) {
  const g = bar.getContext("2d");
  const { min, max } = data.colormap;
  const top = 30, bottom = H - 30, x = 8, w = 16;
  g.clearRect(0, 0, bar.width, bar.height);
  for (let y = top; y <= bottom; y++) {
    const i = Math.round((255 * (bottom - y)) / (bottom - top)) * 3;
    g.fillStyle = `rgb(${lut[i]},${lut[i + 1]},${lut[i + 2]})`;
    g.fillRect(x, y, w, 1);
  }
  g.fillStyle = "#22262c";
  g.font = "12px sans-serif";
  g.fillText("ICI", x, top - 10);
  // Round ticks with their labels, computed as the overlay's (data.colormap.ticks).
  for (const [value, label] of data.colormap.ticks) {
    const y = Math.round(bottom - ((value - min) / (max - min)) * (bottom - top));
    g.fillRect(x + w, y, 4, 1);
    g.fillText(label, x + w + 7, y + 4);
  }
  if (data.ghost) {
    g.fillStyle = "rgb(242,138,48)";
    g.fillRect(x, bottom + 8, 10, 10);
    g.fillStyle = "#22262c";
    g.fillText("ghost", x + 14, bottom + 17);
  }
  if (k < 0) return;
  for (let i = 0; i < 3; i++) {
    const u = Math.min(1, Math.max(0, (S.ici[i][k] - min) / (max - min)));
    const y = bottom - u * (bottom - top);
    g.fillStyle = legColour(i);
    g.beginPath();
    g.moveTo(x - 1, y);
    g.lineTo(x - 7, y - 4);
    g.lineTo(x - 7, y + 4);
    g.fill();
  }
}

// ---- Map -----------------------------------------------------------------------------------
const half = data.map.half_deg;
const toMap = (a, b) => [((deg(a) + half) / (2 * half)) * mapSize, ((half - deg(b)) / (2 * half)) * mapSize];
function drawMapOverlay(k) {
  const g = mapCanvas.getContext("2d");
  g.clearRect(0, 0, mapSize, mapSize);
  g.lineWidth = 2;
  g.strokeStyle = "rgba(255,255,255,0.95)";
  g.beginPath();
  for (let j = 0; j < N; j++) {
    const [x, y] = toMap(S.alpha[j], S.beta[j]);
    if (j === 0) g.moveTo(x, y); else g.lineTo(x, y);
  }
  g.stroke();
  const [x, y] = toMap(S.alpha[k], S.beta[k]);
  g.lineWidth = 2.5;
  g.strokeStyle = "#000";
  g.beginPath();
  g.arc(x, y, 6, 0, 2 * Math.PI);
  g.stroke();
}
mapCanvas.addEventListener("click", (e) => {
  const r = mapCanvas.getBoundingClientRect();
  const a = ((e.clientX - r.left) / r.width) * 2 * half - half;
  const b = half - ((e.clientY - r.top) / r.height) * 2 * half;
  let best = 0, bestD = Infinity;
  for (let j = 0; j < N; j++) {
    const d = (deg(S.alpha[j]) - a) ** 2 + (deg(S.beta[j]) - b) ** 2;
    if (d < bestD) { bestD = d; best = j; }
  }
  setPlaying(false);
  setTime(S.t[best]);
});
mapCanvas.addEventListener("mousemove", (e) => {
  const r = mapCanvas.getBoundingClientRect();
  const n = data.map.cells;
  const col = Math.min(n - 1, Math.floor(((e.clientX - r.left) / r.width) * n));
  const row = Math.min(n - 1, Math.floor(((e.clientY - r.top) / r.height) * n));
  const v = data.map.ici[row * n + col];
  const a = -half + (2 * half * col) / (n - 1), b = half - (2 * half * row) / (n - 1);
  mapCanvas.title = `α = ${a.toFixed(0)}°, β = ${b.toFixed(0)}°: ` + (v >= 0 ? `largest ICI ${v.toFixed(4)}` : "ICI not meaningful");
});

// ---- Plots ---------------------------------------------------------------------------------
const series = [
  { canvas: plots[0], label: "ICI", values: (i, k) => S.ici[i][k] },
  { canvas: plots[1], label: "τ (N)", values: (i, k) => S.tau[i][k] },
  { canvas: plots[2], label: "h (mm)", values: (i, k) => S.h[i][k] * 1e3 },
];
const pad = { l: 48, r: 8, t: 18, b: 28 };
function niceStep(x) {
  const m = 10 ** Math.floor(Math.log10(x));
  return [1, 2, 5, 10].map((f) => f * m).find((s) => s >= x * (1 - 1e-9));
}
for (const s of series) {
  let lo = Infinity, hi = -Infinity;
  for (let i = 0; i < 3; i++) for (let k = 0; k < N; k++) {
    const v = s.values(i, k);
    if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  }
  // A constant series (to rounding: a span under a millionth of its size, as a design at one
  // pose gives) is padded to ±5 % of its size, so that rounding is not stretched to the plot's
  // height with ticks of sixteen digits.
  if (!Number.isFinite(lo)) { lo = 0; hi = 0; }
  const size = Math.max(Math.abs(lo), Math.abs(hi));
  if (!(hi - lo > 1e-6 * size)) {
    const mid = 0.5 * (lo + hi), half = size > 0 ? 0.05 * size : 1;
    lo = mid - half; hi = mid + half;
  }
  const margin = 0.06 * (hi - lo);
  s.lo = lo - margin; s.hi = hi + margin;
  (api.plotRanges ??= []).push([s.lo, s.hi]);
  const c = s.canvas;
  s.x = (time) => pad.l + ((c.width - pad.l - pad.r) * time) / duration;
  s.y = (v) => c.height - pad.b - ((c.height - pad.t - pad.b) * (v - s.lo)) / (s.hi - s.lo);
  const base = document.createElement("canvas");
  base.width = c.width; base.height = c.height;
  const g = base.getContext("2d");
  g.fillStyle = "#fff"; g.fillRect(0, 0, c.width, c.height);
  g.font = "11px sans-serif"; g.fillStyle = "#5a616b"; g.strokeStyle = "#e3e5e8";
  const yStep = niceStep((s.hi - s.lo) / 5);
  for (let v = Math.ceil(s.lo / yStep) * yStep; v <= s.hi; v += yStep) {
    g.beginPath(); g.moveTo(pad.l, s.y(v)); g.lineTo(c.width - pad.r, s.y(v)); g.stroke();
    g.fillText(Math.abs(v) < 1e-12 ? "0" : v.toFixed(Math.max(0, -Math.floor(Math.log10(yStep)))), 4, s.y(v) + 4);
  }
  const xStep = niceStep(duration / 6);
  for (let v = 0; v <= duration + 1e-9; v += xStep) {
    g.beginPath(); g.moveTo(s.x(v), pad.t); g.lineTo(s.x(v), c.height - pad.b); g.stroke();
    g.fillText(v.toFixed(Math.max(0, -Math.floor(Math.log10(xStep)))), s.x(v) - 6, c.height - pad.b + 14);
  }
  g.fillStyle = "#22262c";
  g.fillText(s.label, pad.l, 12);
  g.fillText("t (s)", c.width - pad.r - 26, c.height - 3);
  for (let i = 0; i < 3; i++) {
    g.strokeStyle = legColour(i); g.lineWidth = 1.8;
    g.beginPath();
    for (let k = 0; k < N; k++) {
      const X = s.x(S.t[k]), Y = s.y(s.values(i, k));
      if (k === 0) g.moveTo(X, Y); else g.lineTo(X, Y);
    }
    g.stroke();
  }
  s.base = base;
  c.addEventListener("click", (e) => {
    const r = c.getBoundingClientRect();
    const px = ((e.clientX - r.left) / r.width) * c.width;
    setPlaying(false);
    setTime(((px - pad.l) / (c.width - pad.l - pad.r)) * duration);
  });
}
function drawPlotCursors() {
  for (const s of series) {
    const g = s.canvas.getContext("2d");
    g.drawImage(s.base, 0, 0);
    g.strokeStyle = "#22262c"; g.lineWidth = 1;
    g.beginPath(); g.moveTo(s.x(t), pad.t); g.lineTo(s.x(t), s.canvas.height - pad.b); g.stroke();
  }
}

// ---- The hook ------------------------------------------------------------------------------
Object.assign(api, {
  /** The pose and ICI of the exported sample nearest `time` (exactly export's row there). */
  poseAt(time) {
    const k = nearest(time);
    return { t: S.t[k], alpha: S.alpha[k], beta: S.beta[k], z: S.z[k],
      h: [0, 1, 2].map((i) => S.h[i][k]), ici: [0, 1, 2].map((i) => S.ici[i][k]) };
  },
  seek(time) { setPlaying(false); setTime(time); return t; },
  time: () => t,
  sample: () => shown,
  sampleTimes: () => S.t.slice(),
  play() { setPlaying(true); },
  pause() { setPlaying(false); },
  isPlaying: () => playing,
  /** Black parts on white, no floor: the silhouette the tests compare with the wgpu still's. */
  silhouette(on) {
    silhouette = on;
    scene.background = on ? new THREE.Color(0xffffff) : background;
    if (floor) floor.visible = !on;
    if (grid) grid.visible = !on;
    for (const m of meshes) {
      if (m.userData.part.material === "floor") continue;
      m.material = on ? black : m.userData.material;
    }
    renderer.shadowMap.enabled = !on;
    const k = shown; shown = -1; showSample(k < 0 ? 0 : k);
  },
});

setTime(0);
requestAnimationFrame(frame);
api.ready = true;
