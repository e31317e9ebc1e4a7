// The episode viewer: an MCAP recording of scn_planner (planner/recorder.h)
// read with @mcap/core, its protobuf messages decoded from the schemas in
// the file (FileDescriptorSets, through protobufjs), drawn with three.js:
// the robot's link meshes placed by /tf, the point clouds, the grasps, the
// MPPI rollouts, the placement zone, the contacts and the simulator's true
// objects, at the time the slider picks. Opened from disk (the file input)
// or by scn view (?file=URL). Z is up; every frame hangs from "world".
//
// For tests: ?file=URL&t=F (F in [0, 1] of the episode) draws that moment
// once loaded; window.scnViewer reports {ready, error, messages} and takes
// setFraction(F).
import * as THREE from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import { McapIndexedReader } from "@mcap/core";
import { decompress } from "fzstd";
import protobuf from "protobufjs";
import descriptorExt from "protobufjs/ext/descriptor/index.js";

const CLOUDS = {
  "/perception/scene": { color: 0x2aa8ff, size: 0.006, label: "perceived scene", on: true },
  "/perception/target": { color: 0x3cff5a, size: 0.008, label: "target (measured + completed)", on: true },
  "/perception/completed": { color: 0xff4fd8, size: 0.006, label: "completed surface", on: true },
  "/service/scene": { color: 0xaaaaaa, size: 0.004, label: "cloud sent to the service", on: false },
};
const SCENES = ["/planner/zone", "/planner/grasps", "/planner/mppi", "/planner/contacts", "/sim/objects"];
const ROBOT_COLOR = 0xee8c26;

const api = { ready: false, error: null, messages: 0, setFraction: () => {} };
window.scnViewer = api;
const status = (s) => { document.getElementById("status").textContent = s; };

// --- reading ---------------------------------------------------------------

async function readEpisode(bytes) {
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
  };
  const reader = await McapIndexedReader.Initialize({
    readable,
    decompressHandlers: { zstd: (data, size) => decompress(data, new Uint8Array(Number(size))) },
  });
  const types = new Map();
  for (const [id, schema] of reader.schemasById) {
    const set = descriptorExt.FileDescriptorSet.decode(schema.data);
    types.set(id, protobuf.Root.fromDescriptor(set).lookupType(schema.name));
  }
  const topics = new Map();  // topic -> [{t, msg}] in log-time order
  for await (const m of reader.readMessages()) {
    const ch = reader.channelsById.get(m.channelId);
    const type = types.get(ch.schemaId);
    if (!type) continue;
    if (!topics.has(ch.topic)) topics.set(ch.topic, []);
    topics.get(ch.topic).push({ t: Number(m.logTime) / 1e9, msg: type.decode(m.data) });
    api.messages += 1;
  }
  return topics;
}

// The latest entry at or before t (entries sorted by t), or undefined.
function latest(entries, t) {
  if (!entries || entries.length === 0 || entries[0].t > t) return undefined;
  let lo = 0, hi = entries.length - 1;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (entries[mid].t <= t) lo = mid; else hi = mid - 1;
  }
  return entries[lo];
}

// --- three.js helpers ------------------------------------------------------

const num = (v) => (v === undefined || v === null ? 0 : Number(v));
function poseMatrix(pose) {
  const p = (pose && pose.position) || {}, q = (pose && pose.orientation) || { w: 1 };
  return new THREE.Matrix4().compose(
    new THREE.Vector3(num(p.x), num(p.y), num(p.z)),
    new THREE.Quaternion(num(q.x), num(q.y), num(q.z), q.w === undefined ? 0 : num(q.w)),
    new THREE.Vector3(1, 1, 1));
}
const colorOf = (c) => new THREE.Color(num(c && c.r), num(c && c.g), num(c && c.b));
const alphaOf = (c) => (c && c.a !== undefined ? num(c.a) : 1);
function material(c, kind) {
  const a = alphaOf(c);
  const opts = { color: colorOf(c), transparent: a < 1, opacity: a };
  return kind === "line" ? new THREE.LineBasicMaterial(opts) : new THREE.MeshLambertMaterial(opts);
}
function floats(data) {
  const copy = data.slice();  // aligned
  return new Float32Array(copy.buffer, copy.byteOffset, copy.byteLength / 4);
}

// One SceneEntity as three.js objects in a group placed at its frame.
function entityObject(e) {
  const g = new THREE.Group();
  for (const a of e.arrows || []) {
    const m = poseMatrix(a.pose);
    const len = num(a.shaft_length) + num(a.head_length);
    const dir = new THREE.Vector3(1, 0, 0).transformDirection(m);
    const origin = new THREE.Vector3().setFromMatrixPosition(m);
    const arrow = new THREE.ArrowHelper(dir, origin, len, colorOf(a.color), num(a.head_length),
                                        num(a.head_diameter) / 2);
    g.add(arrow);
  }
  for (const c of e.cubes || []) {
    const s = c.size || {};
    const mesh = new THREE.Mesh(new THREE.BoxGeometry(num(s.x), num(s.y), num(s.z)), material(c.color));
    mesh.applyMatrix4(poseMatrix(c.pose));
    g.add(mesh);
  }
  for (const sp of e.spheres || []) {
    const s = sp.size || {};
    const mesh = new THREE.Mesh(new THREE.SphereGeometry(0.5, 16, 12), material(sp.color));
    mesh.applyMatrix4(poseMatrix(sp.pose));
    mesh.scale.set(num(s.x), num(s.y), num(s.z));
    g.add(mesh);
  }
  for (const l of e.lines || []) {
    const pts = (l.points || []).map((p) => new THREE.Vector3(num(p.x), num(p.y), num(p.z)));
    if (pts.length < 2) continue;
    const line = new THREE.Line(new THREE.BufferGeometry().setFromPoints(pts), material(l.color, "line"));
    line.applyMatrix4(poseMatrix(l.pose));
    g.add(line);
  }
  for (const tr of e.triangles || []) {
    const pos = new Float32Array((tr.points || []).length * 3);
    (tr.points || []).forEach((p, i) => { pos[3 * i] = num(p.x); pos[3 * i + 1] = num(p.y); pos[3 * i + 2] = num(p.z); });
    const geom = new THREE.BufferGeometry();
    geom.setAttribute("position", new THREE.BufferAttribute(pos, 3));
    if (tr.indices && tr.indices.length) geom.setIndex(Array.from(tr.indices));
    geom.computeVertexNormals();
    const mesh = new THREE.Mesh(geom, material(tr.color));
    mesh.applyMatrix4(poseMatrix(tr.pose));
    g.add(mesh);
  }
  return g;
}

function disposeTree(o) {
  o.traverse((c) => {
    if (c.geometry) c.geometry.dispose();
    if (c.material) c.material.dispose();
  });
}

// --- the scene -------------------------------------------------------------

const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
renderer.setSize(window.innerWidth, window.innerHeight);
document.body.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1e2127);
scene.add(new THREE.AmbientLight(0xffffff, 0.75));
const sun = new THREE.DirectionalLight(0xffffff, 0.5);
sun.position.set(1, -1, 2);
scene.add(sun);
const camera = new THREE.PerspectiveCamera(45, window.innerWidth / window.innerHeight, 0.01, 50);
camera.up.set(0, 0, 1);
camera.position.set(2.0, -1.6, 1.5);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.set(0.6, 0, 0.2);
controls.update();
const grid = new THREE.GridHelper(2, 20, 0x444444, 0x333333);
grid.rotation.x = Math.PI / 2;
scene.add(grid);
const world = new THREE.Group();
scene.add(world);

let topics = new Map();
let frames = new Map();      // frame id -> Group
let frameTfs = new Map();    // child frame id -> [{t, parent, m}]
let t0 = 0, t1 = 1, now = 0;
const clouds = new Map();    // topic -> Points
const drawn = new Map();     // topic -> {entry, object}

function frame(id) {
  if (!id || id === "world") return world;
  if (!frames.has(id)) {
    const g = new THREE.Group();
    g.matrixAutoUpdate = false;
    frames.set(id, g);
    world.add(g);  // re-parented once its transform is known
  }
  return frames.get(id);
}

function indexTransforms() {
  frameTfs = new Map();
  for (const { t, msg } of topics.get("/tf") || []) {
    for (const tf of msg.transforms || []) {
      const tr = tf.translation || {}, r = tf.rotation || { w: 1 };
      const m = poseMatrix({ position: tr, orientation: r });
      if (!frameTfs.has(tf.child_frame_id)) frameTfs.set(tf.child_frame_id, []);
      frameTfs.get(tf.child_frame_id).push({ t, parent: tf.parent_frame_id, m });
    }
  }
}

function placeFrames(t) {
  for (const [child, entries] of frameTfs) {
    const e = latest(entries, t) || entries[0];
    const g = frame(child), parent = frame(e.parent);
    if (g.parent !== parent) parent.add(g);
    g.matrix.copy(e.m);
    g.matrixWorldNeedsUpdate = true;
  }
}

function showClouds(t) {
  for (const [topic, style] of Object.entries(CLOUDS)) {
    const e = latest(topics.get(topic), t);
    let pts = clouds.get(topic);
    if (!e || !style.on) { if (pts) pts.visible = false; continue; }
    if (!pts || pts.userData.entry !== e) {
      if (pts) { pts.parent.remove(pts); disposeTree(pts); }
      const geom = new THREE.BufferGeometry();
      const stride = num(e.msg.point_stride) / 4;
      const all = floats(e.msg.data);
      const xyz = new Float32Array((all.length / stride) * 3);
      for (let i = 0, k = 0; i + 2 < all.length; i += stride, k += 3) {
        xyz[k] = all[i]; xyz[k + 1] = all[i + 1]; xyz[k + 2] = all[i + 2];
      }
      geom.setAttribute("position", new THREE.BufferAttribute(xyz, 3));
      pts = new THREE.Points(geom, new THREE.PointsMaterial({ color: style.color, size: style.size }));
      pts.userData.entry = e;
      frame(e.msg.frame_id).add(pts);
      clouds.set(topic, pts);
    }
    pts.visible = true;
  }
}

function showScenes(t) {
  for (const topic of SCENES) {
    const e = latest(topics.get(topic), t);
    const d = drawn.get(topic);
    if (d && d.entry === e) continue;
    if (d) { for (const o of d.objects) { o.parent.remove(o); disposeTree(o); } }
    const objects = [];
    if (e) {
      for (const ent of e.msg.entities || []) {
        const o = entityObject(ent);
        frame(ent.frame_id).add(o);
        objects.push(o);
      }
    }
    drawn.set(topic, { entry: e, objects });
  }
}

function showLog(t) {
  const entries = topics.get("/planner/log") || [];
  const lines = entries.filter((e) => e.t <= t).slice(-4).map((e) => e.msg.message);
  document.getElementById("log").textContent = lines.join("\n");
}

function setTime(t) {
  now = Math.min(Math.max(t, t0), t1);
  placeFrames(now);
  showClouds(now);
  showScenes(now);
  showLog(now);
  document.getElementById("time").textContent = `${(now - t0).toFixed(2)} / ${(t1 - t0).toFixed(2)} s`;
  renderer.render(scene, camera);
}
api.setFraction = (f) => {
  document.getElementById("timeline").value = String(Math.round(1000 * f));
  setTime(t0 + f * (t1 - t0));
};

function legend() {
  const rows = [[ROBOT_COLOR, "robot links (/tf, /robot/links)"]];
  for (const [topic, s] of Object.entries(CLOUDS)) if (topics.has(topic)) rows.push([s.color, `${s.label} ${s.on ? "" : "(hidden)"}`]);
  document.getElementById("legend").innerHTML = rows
    .map(([c, l]) => `<div><span style="background:#${c.toString(16).padStart(6, "0")}"></span>${l}</div>`)
    .join("") + "<div>grasps green, rollouts grey, plan red, zone blue, contacts pink</div>";
}

async function open(bytes, name) {
  status(`reading ${name} ...`);
  try {
    for (const g of frames.values()) { g.parent.remove(g); disposeTree(g); }
    frames = new Map(); clouds.clear(); drawn.clear();
    topics = await readEpisode(bytes);
    indexTransforms();
    // The robot: each link's mesh in its frame, drawn once.
    const links = (topics.get("/robot/links") || [])[0];
    if (links) for (const ent of links.msg.entities || []) {
      for (const tr of ent.triangles || []) tr.color = { r: ((ROBOT_COLOR >> 16) & 255) / 255, g: ((ROBOT_COLOR >> 8) & 255) / 255, b: (ROBOT_COLOR & 255) / 255, a: 1 };
      frame(ent.frame_id).add(entityObject(ent));
    }
    let lo = Infinity, hi = -Infinity;
    for (const entries of topics.values()) for (const e of entries) { lo = Math.min(lo, e.t); hi = Math.max(hi, e.t); }
    t0 = lo; t1 = Math.max(hi, lo + 1e-3);
    legend();
    const f = Number(new URLSearchParams(location.search).get("t") || "0");
    api.setFraction(Math.min(Math.max(f, 0), 1));
    status(`${name}: ${api.messages} messages on ${topics.size} topics`);
    api.ready = true;
  } catch (e) {
    api.error = String(e && e.stack ? e.stack : e);
    status(`cannot read ${name}: ${e}`);
  }
}

// --- controls --------------------------------------------------------------

document.getElementById("timeline").addEventListener("input", (ev) => {
  setTime(t0 + (Number(ev.target.value) / 1000) * (t1 - t0));
});
document.getElementById("file").addEventListener("change", async (ev) => {
  const f = ev.target.files[0];
  if (f) open(new Uint8Array(await f.arrayBuffer()), f.name);
});
let playing = false, last = 0;
document.getElementById("play").addEventListener("click", () => { playing = !playing; last = performance.now(); });
controls.addEventListener("change", () => renderer.render(scene, camera));
window.addEventListener("resize", () => {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
  renderer.render(scene, camera);
});
function tick(ms) {
  if (playing && api.ready) {
    const next = now + (ms - last) / 1000;
    last = ms;
    if (next >= t1) playing = false;
    api.setFraction((Math.min(next, t1) - t0) / (t1 - t0));
  }
  requestAnimationFrame(tick);
}
requestAnimationFrame(tick);

// ?file=URL: the episode scn view serves (or any URL the page may read).
const fileUrl = new URLSearchParams(location.search).get("file");
if (fileUrl) {
  fetch(fileUrl)
    .then((r) => { if (!r.ok) throw new Error(`${fileUrl}: HTTP ${r.status}`); return r.arrayBuffer(); })
    .then((b) => open(new Uint8Array(b), fileUrl))
    .catch((e) => { api.error = String(e); status(String(e)); });
}
renderer.render(scene, camera);
