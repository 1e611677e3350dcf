// skyswarm's live view: a client of the Foxglove WebSocket protocol (foxglove.websocket.v1) served by
// swarm-view on the same port. It draws the channels' foxglove.SceneUpdate entities with three.js, moves the
// vehicles with /tf, shows the scans (/scans), the status panel (/summary), the events (/events) and its own
// drops (/view/client). It reconnects by itself when the bridge goes away and comes back.
// window.skyswarmView is a small hook for tests: what the page holds, never a way to change it.
import * as THREE from "three";
import { OrbitControls } from "./three/OrbitControls.js";

// /scans only while its box is ticked: the bridge then reads every vehicle's lidar, which costs it more than
// everything else together.
const WANTED = ["/world", "/vehicles", "/plans", "/tf", "/events", "/summary", "/view/client"];
const $ = (id) => document.getElementById(id);

// --- three.js scene ----------------------------------------------------------------------------------
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
$("scene").appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1b1e23);
const camera = new THREE.PerspectiveCamera(50, 1, 0.1, 2000);
camera.up.set(0, 0, 1);
camera.position.set(-18, -22, 16);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.set(0, 0, 1);
scene.add(new THREE.AmbientLight(0xffffff, 0.7));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(10, -15, 30);
scene.add(sun);
const grid = new THREE.GridHelper(200, 200, 0x30363d, 0x262a30);
grid.rotation.x = Math.PI / 2;
scene.add(grid);

function resize() {
  renderer.setSize(window.innerWidth, window.innerHeight);
  camera.aspect = window.innerWidth / Math.max(1, window.innerHeight);
  camera.updateProjectionMatrix();
}
window.addEventListener("resize", resize);
resize();

const entities = new Map(); // entity id -> { group, base: THREE.Vector3 (vehicles: the sphere's position) }
const scans = new Map(); // agent -> THREE.Points
const vehicles = new Map(); // agent id -> { x, y, z, t } from /tf
let summary = null;
let connected = false;
let simTime = 0;
let framesReceived = 0;

const material = (c, kind) => {
  const opts = { color: new THREE.Color(c.r, c.g, c.b), transparent: c.a < 1, opacity: c.a };
  return kind === "line" ? new THREE.LineBasicMaterial(opts) : new THREE.MeshStandardMaterial({ ...opts, roughness: 0.7 });
};
const place = (obj, pose) => {
  obj.position.set(pose.position.x, pose.position.y, pose.position.z);
  obj.quaternion.set(pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w);
};
function label(text, size) {
  const canvas = document.createElement("canvas");
  const ctx = canvas.getContext("2d");
  ctx.font = "bold 48px sans-serif";
  canvas.width = Math.ceil(ctx.measureText(text).width) + 16;
  canvas.height = 64;
  ctx.font = "bold 48px sans-serif";
  ctx.fillStyle = "#ffffff";
  ctx.textBaseline = "middle";
  ctx.fillText(text, 8, 32);
  const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map: new THREE.CanvasTexture(canvas), depthTest: false }));
  sprite.scale.set((size * canvas.width) / canvas.height, size, 1);
  return sprite;
}
function dispose(group) {
  group.traverse((o) => {
    if (o.geometry) o.geometry.dispose();
    if (o.material) {
      if (o.material.map) o.material.map.dispose();
      o.material.dispose();
    }
  });
}

// One foxglove.SceneEntity as a three.js group (spheres, cubes, cylinders, lines, texts: what the bridge sends).
function build(e) {
  const group = new THREE.Group();
  let base = null;
  for (const s of e.spheres) {
    const m = new THREE.Mesh(new THREE.SphereGeometry(0.5, 24, 16), material(s.color));
    m.scale.set(s.size.x, s.size.y, s.size.z);
    place(m, s.pose);
    group.add(m);
    if (!base) base = m.position.clone();
  }
  for (const c of e.cubes) {
    const m = new THREE.Mesh(new THREE.BoxGeometry(c.size.x, c.size.y, c.size.z), material(c.color));
    place(m, c.pose);
    group.add(m);
  }
  for (const c of e.cylinders) {
    const g = new THREE.CylinderGeometry(0.5 * c.top_scale, 0.5 * c.bottom_scale, 1, 32);
    g.rotateX(Math.PI / 2); // three's cylinders stand along y, Foxglove's along z
    const m = new THREE.Mesh(g, material(c.color));
    m.scale.set(c.size.x, c.size.y, c.size.z);
    place(m, c.pose);
    group.add(m);
  }
  for (const l of e.lines) {
    const g = new THREE.BufferGeometry().setFromPoints(l.points.map((p) => new THREE.Vector3(p.x, p.y, p.z)));
    const m = l.type === 2 ? new THREE.LineSegments(g, material(l.color, "line")) : new THREE.Line(g, material(l.color, "line"));
    if (l.type === 1 && m.isLine) m.geometry.setFromPoints([...l.points, l.points[0]].map((p) => new THREE.Vector3(p.x, p.y, p.z)));
    place(m, l.pose);
    group.add(m);
  }
  for (const t of e.texts) {
    const s = label(t.text, t.font_size);
    place(s, t.pose);
    group.add(s);
  }
  return { group, base };
}

function sceneUpdate(msg) {
  for (const d of msg.deletions) {
    const ids = d.type === 1 ? [...entities.keys()] : [d.id];
    for (const id of ids) {
      const old = entities.get(id);
      if (old) {
        scene.remove(old.group);
        dispose(old.group);
        entities.delete(id);
      }
    }
  }
  for (const e of msg.entities) {
    const old = entities.get(e.id);
    if (old) {
      scene.remove(old.group);
      dispose(old.group);
    }
    const built = build(e);
    if (e.id === "bounds" && !entities.has("bounds")) frame(built.group);
    entities.set(e.id, built);
    scene.add(built.group);
    const m = /^vehicle\/(\d+)$/.exec(e.id);
    if (m) moveVehicle(Number(m[1])); // where /tf has seen it since
  }
}

// The orbit camera looks at the world's bounds from a corner, once they are known.
function frame(bounds) {
  const box = new THREE.Box3().setFromObject(bounds);
  if (box.isEmpty()) return;
  const center = box.getCenter(new THREE.Vector3());
  const size = box.getSize(new THREE.Vector3()).length();
  controls.target.copy(center);
  camera.position.set(center.x - 0.45 * size, center.y - 0.6 * size, center.z + 0.45 * size);
  camera.far = Math.max(2000, 10 * size);
  camera.updateProjectionMatrix();
}

// /tf moves a vehicle's entity between two /vehicles updates.
function moveVehicle(id) {
  const e = entities.get(`vehicle/${id}`);
  const v = vehicles.get(id);
  if (!e || !v || !e.base) return;
  e.group.position.set(v.x - e.base.x, v.y - e.base.y, v.z - e.base.z);
}

function transforms(msg) {
  for (const t of msg.transforms) {
    const m = /^agent_(\d+)$/.exec(t.child_frame_id);
    if (!m) continue;
    const id = Number(m[1]);
    vehicles.set(id, { x: t.translation.x, y: t.translation.y, z: t.translation.z,
                       t: t.timestamp.sec + t.timestamp.nsec * 1e-9 });
    moveVehicle(id);
  }
}

function pointCloud(msg, key) {
  const bytes = Uint8Array.from(atob(msg.data), (c) => c.charCodeAt(0));
  const points = new Float32Array(bytes.buffer, 0, Math.floor(bytes.length / 4));
  let p = scans.get(key);
  if (!p) {
    p = new THREE.Points(new THREE.BufferGeometry(), new THREE.PointsMaterial({ color: 0x58a6ff, size: 0.06 }));
    scans.set(key, p);
    scene.add(p);
  }
  p.geometry.setAttribute("position", new THREE.BufferAttribute(points, 3));
  p.geometry.computeBoundingSphere();
  p.visible = $("scans").checked;
}

// --- the status panel --------------------------------------------------------------------------------
const fmt = (x, d = 2) => (x === null || x === undefined ? "–" : Number(x).toFixed(d));
function showSummary(s) {
  summary = s;
  $("scenario").textContent = s.scenario ? `· ${s.scenario}` : "";
  $("simtime").textContent = fmt(s.sim_time);
  $("rtf").textContent = fmt(s.realtime_factor);
  $("phase").textContent = s.phase;
  $("minsep").textContent = s.min_separation === null ? "–" : `${fmt(s.min_separation)} m`;
  $("minsep").className = s.min_separation !== null && s.min_separation < s.d_uav ? "alarm" : "";
  $("duav").textContent = fmt(s.d_uav);
  $("collisions").textContent = s.collisions;
  $("collisions").className = s.collisions > 0 ? "alarm" : "";
  $("pairs").innerHTML = s.close_pairs.map((p) =>
    `<span class="alarm">agents ${p.a} and ${p.b} are ${fmt(p.distance)} m apart (closer than d_uav)</span>`).join("<br>");
  const body = $("agents").querySelector("tbody");
  body.innerHTML = s.agents.map((a) => `<tr><td>${a.id}</td><td class="${a.state === "failed" || a.state === "emergency" ? "alarm" : ""}">${a.state}</td>` +
    `<td class="${a.vehicle === "crashed" || a.vehicle === "lost" || a.vehicle === "failsafe" ? "alarm" : ""}">${a.vehicle}</td>` +
    `<td class="${a.at_goal ? "ok" : ""}">${a.at_goal ? "✓" : ""}</td><td>${fmt(a.distance_to_goal, 1)} m</td></tr>`).join("");
  const select = $("camera");
  for (const a of s.agents) {
    if (![...select.options].some((o) => o.value === String(a.id))) {
      const o = document.createElement("option");
      o.value = String(a.id);
      o.textContent = `follow agent ${a.id}`;
      select.appendChild(o);
    }
  }
}
const events = [];
function showEvent(log) {
  events.push(`t=${fmt(log.timestamp.sec + log.timestamp.nsec * 1e-9)} ${log.message}`);
  while (events.length > 8) events.shift();
  $("events").textContent = events.join("\n");
}

// --- the protocol ------------------------------------------------------------------------------------
let ws = null;
let retry = 500;
const topicsBySubscription = new Map();
let nextSubscription = 1;
let scanSlot = 0;
let scanChannel = null;
let scanSubscription = null;
// Subscribes to /scans while the box is ticked, and unsubscribes when it is not.
function subscribeScans() {
  if (!ws || ws.readyState !== WebSocket.OPEN || scanChannel === null) return;
  const want = $("scans").checked;
  if (want && scanSubscription === null) {
    scanSubscription = nextSubscription++;
    topicsBySubscription.set(scanSubscription, "/scans");
    ws.send(JSON.stringify({ op: "subscribe", subscriptions: [{ id: scanSubscription, channelId: scanChannel }] }));
  } else if (!want && scanSubscription !== null) {
    ws.send(JSON.stringify({ op: "unsubscribe", subscriptionIds: [scanSubscription] }));
    topicsBySubscription.delete(scanSubscription);
    scanSubscription = null;
  }
}
function connect() {
  const url = `${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/`;
  ws = new WebSocket(url, ["foxglove.websocket.v1"]);
  ws.binaryType = "arraybuffer";
  ws.onopen = () => {
    connected = true;
    retry = 500;
    $("connection").textContent = "connected";
    $("connection").className = "up";
    api("GET", "/api/recording").then(showRecording).catch(() => {});
  };
  ws.onclose = () => {
    connected = false;
    topicsBySubscription.clear();
    scanSubscription = null;
    $("connection").textContent = "reconnecting…";
    $("connection").className = "down";
    setTimeout(connect, retry);
    retry = Math.min(retry * 2, 4000);
  };
  ws.onmessage = (event) => {
    if (typeof event.data === "string") {
      const msg = JSON.parse(event.data);
      if (msg.op === "advertise") {
        const subscriptions = [];
        for (const c of msg.channels) {
          if (c.topic === "/scans") scanChannel = c.id;
          if (!WANTED.includes(c.topic)) continue;
          const id = nextSubscription++;
          topicsBySubscription.set(id, c.topic);
          subscriptions.push({ id, channelId: c.id });
        }
        ws.send(JSON.stringify({ op: "subscribe", subscriptions }));
        subscribeScans();
      }
      return;
    }
    const view = new DataView(event.data);
    const op = view.getUint8(0);
    if (op === 2) {
      simTime = Number(view.getBigUint64(1, true)) * 1e-9;
      return;
    }
    if (op !== 1) return;
    framesReceived++;
    const topic = topicsBySubscription.get(view.getUint32(1, true));
    const msg = JSON.parse(new TextDecoder().decode(new Uint8Array(event.data, 13)));
    if (topic === "/world" || topic === "/vehicles" || topic === "/plans") sceneUpdate(msg);
    else if (topic === "/tf") transforms(msg);
    else if (topic === "/scans") {
      // The newest scan of each vehicle, more or less: one slot per agent, the oldest replaced.
      scanSlot = (scanSlot + 1) % Math.max(1, summary ? summary.agents.length : 1);
      pointCloud(msg, scanSlot);
    }
    else if (topic === "/summary") showSummary(msg);
    else if (topic === "/events") showEvent(msg);
    else if (topic === "/view/client") $("drops").textContent = msg.dropped;
  };
}
connect();

$("scans").addEventListener("change", () => {
  scans.forEach((p) => (p.visible = $("scans").checked));
  subscribeScans();
});

// --- a recording, with a timeline (the bridge's /api/recording: it plays the file through its own scene) ---
let recording = null; // the bridge's timeline: { name, start, end, time }, or null for the live swarm
let playing = false;
let seeking = false;
let pendingSeek = null;
async function api(method, path, body) {
  const r = await fetch(path, { method, body });
  const j = await r.json();
  if (!r.ok) throw new Error(j.error || r.statusText);
  return j;
}
function showRecording(info) {
  if (recording && info.open && info.time < recording.time) {
    events.length = 0; // the bridge sends the events again from the start
    $("events").textContent = "";
  }
  recording = info.open ? info : null;
  $("timeline").hidden = !recording;
  if (!recording) return;
  $("recording-name").textContent = info.name;
  $("scrub").min = String(info.start);
  $("scrub").max = String(info.end);
  if (!seeking || pendingSeek === null) $("scrub").value = String(info.time);
  $("scrub-time").textContent = fmt(info.time);
  $("scrub-end").textContent = fmt(info.end);
}
// One seek at a time; the newest asked for while one runs goes next.
async function seek(t) {
  if (seeking) {
    pendingSeek = t;
    return;
  }
  seeking = true;
  try {
    showRecording(await api("GET", `/api/recording/seek?t=${t}`));
    $("recording-status").textContent = "";
  } catch (e) {
    $("recording-status").textContent = e.message;
  }
  seeking = false;
  if (pendingSeek !== null) {
    const next = pendingSeek;
    pendingSeek = null;
    seek(next);
  }
}
$("open-recording").addEventListener("change", async () => {
  const file = $("open-recording").files[0];
  if (!file) return;
  $("recording-status").textContent = `opening ${file.name} (${(file.size / 1e6).toFixed(1)} MB)…`;
  try {
    playing = false;
    $("play").textContent = "play";
    vehicles.clear();
    showRecording(await api("POST", `/api/recording?name=${encodeURIComponent(file.name)}`, file));
    $("recording-status").textContent = "";
  } catch (e) {
    $("recording-status").textContent = `${file.name}: ${e.message}`;
  }
});
$("scrub").addEventListener("input", () => seek(Number($("scrub").value)));
$("play").addEventListener("click", () => {
  playing = !playing;
  $("play").textContent = playing ? "pause" : "play";
});
setInterval(() => { // play: 0.1 s of sim time every 0.1 s of wall time
  if (!playing || !recording || seeking) return;
  if (recording.time >= recording.end) {
    playing = false;
    $("play").textContent = "play";
    return;
  }
  seek(Math.min(recording.end, recording.time + 0.1));
}, 100);
$("close-recording").addEventListener("click", async () => {
  playing = false;
  $("play").textContent = "play";
  vehicles.clear();
  try {
    showRecording(await api("POST", "/api/recording/close"));
  } catch (e) {
    $("recording-status").textContent = e.message;
  }
});
api("GET", "/api/recording").then(showRecording).catch(() => {});

// --- rendering and the cameras -----------------------------------------------------------------------
let followed = null;
$("camera").addEventListener("change", () => {
  followed = $("camera").value === "orbit" ? null : Number($("camera").value);
});
function animate() {
  requestAnimationFrame(animate);
  if (followed !== null && vehicles.has(followed)) {
    const v = vehicles.get(followed);
    const offset = camera.position.clone().sub(controls.target);
    controls.target.set(v.x, v.y, v.z);
    camera.position.copy(controls.target).add(offset.setLength(Math.min(Math.max(offset.length(), 3), 12)));
  }
  controls.update();
  renderer.render(scene, camera);
}
animate();

window.skyswarmView = {
  connected: () => connected,
  simTime: () => simTime,
  framesReceived: () => framesReceived,
  vehicles: () => [...vehicles.entries()].map(([id, v]) => ({ id, ...v })),
  entities: () => [...entities.keys()],
  summary: () => summary,
  recording: () => recording,
  follow: (id) => { $("camera").value = String(id); followed = id; },
};
