// A real Foxglove WebSocket client against the SkyArm bridge (components/bridge), driven by
// run_bridge.sh:
//
//   node client.mjs run  --url WS --stop FILE --mcap FILE.mcap [--link-length L]
//   node client.mjs relay --url WS --stop FILE --mcap FILE.mcap
//
// `run`: while a lockstep run is recorded to FILE.mcap, the @foxglove/ws-protocol client
// (FoxgloveClient over the `ws` package, the client Foxglove's own tools use) subscribes to
// skyarm/plant/state and to the bridge's skyarm/bridge/tf, skyarm/bridge/scene and
// skyarm/bridge/tracking; once FILE (the stop file) exists it reads the recording with
// @mcap/core and checks, by sequence number:
//   - every relayed state's bytes equal the recorded message's bytes, and its
//     @foxglove/rosmsg2-serialization decoding (with the channel's advertised ros2msg schema)
//     equals the recorded one's;
//   - every FrameTransforms: the airframe at eta[0:3] with the ZYX-Euler quaternion of
//     eta[3:6], each link's centre of mass and orientation from an independent forward
//     kinematics of the planar arm (link length L), the reference at eta_d[0:3] (the recorded
//     trajectory segment evaluated at the state's sim_time);
//   - every tracking message: error = eta - eta_d of the recorded state and segment,
//     observer_error = ||delta - delta_hat|| of the recorded truth and estimate;
//   - the state channel is unadvertised once the run's writers are gone.
// At the same time it runs the misbehaving clients the bridge must survive: one that sends
// bytes that are not HTTP, one that sends invalid JSON, an unknown channel and a binary frame
// (it must get three status errors), one that disconnects in the middle of a frame, and a
// slow one that subscribes to everything and stops reading (the bridge must drop for it, not
// for the main client). run_bridge.sh checks the bridge's log lines for each.
// `live`: no recording; the relayed states must decode with the advertised schema, come from
// the plant, carry kDof = 8 coordinates and non-decreasing sequence numbers (the secured test).
// `sink` (bench/bridge_bench.sh): subscribes to every channel and counts, no checks.
// `relay`: the bridge relays a run (secured) or `skyarm play`; every relayed state must equal the
// recorded message of the same seq, byte for byte.
// Exit 0 if everything holds, 1 with FAIL lines if not.
import fs from "node:fs";
import net from "node:net";
import { McapIndexedReader } from "@mcap/core";
import { parse as parseMsgDef } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import wsProtocol from "@foxglove/ws-protocol";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;  // a CommonJS package

const args = process.argv.slice(2);
const phase = args[0];
const opt = (name, def) => {
  const i = args.indexOf(name);
  return i >= 0 ? args[i + 1] : def;
};
const url = opt("--url");
const stopFile = opt("--stop");
const mcapFile = opt("--mcap");
const linkLength = Number(opt("--link-length", "0.15"));
const layoutFile = opt("--layout");
if (!["run", "relay", "sink", "live"].includes(phase) || !url || !stopFile || !mcapFile) {
  console.error("usage: node client.mjs run|relay --url WS --stop FILE --mcap FILE.mcap [--link-length L]");
  process.exit(2);
}

let failures = 0;
function fail(msg) {
  failures++;
  if (failures <= 40) console.error("FAIL: " + msg);
}
const log = (m) => console.log("client: " + m);

// ---- the main client ----------------------------------------------------------------------
const wanted = phase === "run"
  ? ["skyarm/plant/state", "skyarm/bridge/tf", "skyarm/bridge/scene", "skyarm/bridge/tracking"]
  : ["skyarm/plant/state"];
const received = new Map(wanted.map((t) => [t, []]));
const advertised = new Map();  // channel id -> channel
const everAdvertised = new Map();  // topic -> channel (the layout check)
const subscriptions = new Map();  // subscription id -> topic
const readers = new Map();  // topic -> MessageReader
let serverInfo;
let sinkCount = 0;
let unadvertisedState = false;
// Whether the bridge had advertised the reference trajectory when a message arrived. Before it
// has discovered the reference's writer the bridge draws the plant without eta_d (a live view
// joins whatever runs); once it has, it draws nothing until the segment is in and the reference
// in every view after. The socket is ordered, so this flag, taken on arrival, tells them apart.
let referenceAdvertised = false;
const statuses = [];

const client = new FoxgloveClient({ ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
client.on("error", (e) => fail(`main client error: ${e.message}`));
client.on("serverInfo", (info) => { serverInfo = info; });
client.on("status", (s) => statuses.push(s));
client.on("advertise", (channels) => {
  for (const ch of channels) {
    advertised.set(ch.id, ch);
    everAdvertised.set(ch.topic, ch);
    if (ch.topic === "skyarm/reference/trajectory") referenceAdvertised = true;
    if (phase !== "sink" && !wanted.includes(ch.topic)) continue;
    if (!received.has(ch.topic)) received.set(ch.topic, []);
    if (ch.encoding === "cdr") {
      if (ch.schemaEncoding !== "ros2msg") fail(`${ch.topic}: schemaEncoding ${ch.schemaEncoding}, not ros2msg`);
      readers.set(ch.topic, new MessageReader(parseMsgDef(ch.schema, { ros2: true })));
    } else if (ch.encoding !== "json" || ch.schemaEncoding !== "jsonschema") {
      fail(`${ch.topic}: encoding ${ch.encoding}/${ch.schemaEncoding}`);
    }
    const sub = client.subscribe(ch.id);
    subscriptions.set(sub, ch.topic);
  }
});
client.on("unadvertise", (ids) => {
  for (const id of ids) {
    if (advertised.get(id)?.topic === "skyarm/plant/state") unadvertisedState = true;
    advertised.delete(id);
  }
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const topic = subscriptions.get(subscriptionId);
  if (!topic) return fail(`message for unknown subscription ${subscriptionId}`);
  if (phase === "sink") { sinkCount++; return; }
  const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength).slice();
  received.get(topic).push({ timestamp, bytes, afterReference: referenceAdvertised });
});

// ---- the misbehaving clients (run phase) --------------------------------------------------
const badStatuses = [];
const extra = [];
function misbehave() {
  const u = new URL(url);
  // 1. Not HTTP at all.
  const raw = net.connect(Number(u.port), u.hostname, () => {
    raw.write("\x16\x03\x01 this is not an HTTP upgrade\r\n\r\n");
    setTimeout(() => raw.destroy(), 300);
  });
  raw.on("error", () => {});
  // 2. A WebSocket client that sends invalid JSON, an unknown channel and a binary frame.
  const bad = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  bad.on("message", (data, isBinary) => {
    if (isBinary) return;
    const m = JSON.parse(data.toString());
    if (m.op === "status") badStatuses.push(m);
  });
  bad.on("open", () => {
    bad.send("{this is not json");
    bad.send(JSON.stringify({ op: "subscribe", subscriptions: [{ id: 1, channelId: 999 }] }));
    bad.send(Buffer.from([1, 2, 3, 4]), { binary: true });
  });
  bad.on("error", () => {});
  extra.push(bad);
  // 3. Disconnects in the middle of a frame: a masked text frame header announcing 200 bytes,
  //    10 of them, then the socket is destroyed.
  const cut = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  cut.on("open", () => {
    const sock = cut._socket;
    sock.write(Buffer.from([0x81, 0x80 | 126, 0x00, 200, 1, 2, 3, 4, ...Array(10).fill(65)]));
    setTimeout(() => sock.destroy(), 200);
  });
  cut.on("error", () => {});
  // 4. Slow: subscribes to every channel, then stops reading its socket.
  const slow = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  let subId = 0;
  slow.on("message", (data, isBinary) => {
    if (isBinary) return;
    const m = JSON.parse(data.toString());
    if (m.op !== "advertise") return;
    slow.send(JSON.stringify({ op: "subscribe", subscriptions: m.channels.map((c) => ({ id: subId++, channelId: c.id })) }));
    // The plant's state is advertised when the run starts, before any of its data: stop
    // reading for good then. (Whether the kernel's buffers take the whole short run depends
    // on how they grew; slow_client.py, with a small receive buffer, is the one that always
    // makes the bridge drop.)
    if (m.channels.some((c) => c.topic === "skyarm/plant/state")) slow._socket.pause();
  });
  slow.on("error", () => {});
  extra.push(slow);
}

// ---- wait for the stop file, then check ----------------------------------------------------
await new Promise((resolve) => client.on("open", resolve));
log("connected");
if (phase === "run") misbehave();
// Ready: the main client holds its bridge-channel subscriptions (run: tf, scene, tracking;
// sink: those and the alarms), or is connected (play, live). The relayed topics' channels come
// when their writers do.
const t0 = Date.now();
const readyCount = phase === "run" ? 3 : phase === "sink" ? 4 : 0;
while (subscriptions.size < readyCount && Date.now() - t0 < 20000) await new Promise((r) => setTimeout(r, 50));
log("ready");
while (!fs.existsSync(stopFile)) await new Promise((r) => setTimeout(r, 100));
client.close();
for (const e of extra) e.terminate();

if (!serverInfo) fail("no serverInfo");
if (phase === "sink") {
  log(`sink: ${sinkCount} messages on ${subscriptions.size} subscriptions`);
  process.exit(failures > 0 ? 1 : 0);
}
if (phase === "live") {
  const reader = readers.get("skyarm/plant/state");
  const states = received.get("skyarm/plant/state");
  let last = -1n;
  for (const { bytes: b } of states) {
    const m = reader.readMessage(b);
    if (m.header.source_id !== "plant") fail(`state from ${m.header.source_id}`);
    // Relayed as DDS carried it: the secured realtime loop can diverge on a starved 2-core host
    // (its states are then NaN, which decode as NaN); the loop's health is not this test's.
    if (m.eta.length !== 8) fail(`state ${m.header.seq}: eta ${m.eta}`);
    if (m.header.seq < last) fail(`state seq ${m.header.seq} after ${last}`);  // state 0 repeats until the loop closes
    last = m.header.seq;
  }
  log(`live: ${states.length} states decoded, last seq ${last}`);
  // The bridge relays every tenth state here (its default relay_rate, 100 Hz): a 3 s run is ~300.
  if (states.length < 100) fail(`only ${states.length} states relayed (need >= 100)`);
  if (failures > 0) process.exit(1);
  log("OK");
  process.exit(0);
}
for (const [topic, msgs] of received) log(`${topic}: ${msgs.length} messages`);

// The recording.
const bytes = new Uint8Array(fs.readFileSync(mcapFile));
const mcap = await McapIndexedReader.Initialize({
  readable: { size: async () => BigInt(bytes.length), read: async (o, s) => bytes.subarray(Number(o), Number(o + s)) },
});
const topicOf = new Map([...mcap.channelsById].map(([id, ch]) => [id, ch.topic]));
const recorded = new Map();  // topic -> [{bytes, msg}]
const recReaders = new Map();
for (const [id, ch] of mcap.channelsById) {
  const schema = mcap.schemasById.get(ch.schemaId);
  recReaders.set(id, new MessageReader(parseMsgDef(new TextDecoder().decode(schema.data), { ros2: true })));
  recorded.set(ch.topic, []);
}
for await (const m of mcap.readMessages()) {
  recorded.get(topicOf.get(m.channelId)).push({ bytes: m.data, msg: recReaders.get(m.channelId).readMessage(m.data) });
}
// A lockstep plant may write a state again (republish after a missed command): every recorded
// sample of a seq counts.
const statesBySeq = new Map();
for (const r of recorded.get("skyarm/plant/state")) {
  const k = String(r.msg.header.seq);
  if (!statesBySeq.has(k)) statesBySeq.set(k, []);
  statesBySeq.get(k).push(r);
}
const stateBySeq = new Map([...statesBySeq].map(([k, v]) => [k, v[v.length - 1]]));
// eta_d at time t, evaluated independently from the recorded trajectory segments: the one with
// the latest t_start <= t, constant[i] + sum of a cos(omega t + phase) exp(-decay t) over the
// terms of coordinate i (JavaScript's Math, not the bridge's libm: compared to 1e-9).
const segments = recorded.get("skyarm/reference/trajectory").map((r) => r.msg).sort((a, b) => a.t_start - b.t_start);
function referenceAt(t) {
  const seg = segments.filter((s) => s.t_start <= t).pop();
  if (!seg) return undefined;
  const eta = Array.from(seg.constant);
  for (const term of seg.terms) {
    eta[term.coordinate] += term.amplitude * Math.cos(term.omega * t + term.phase) * Math.exp(-term.decay * t);
  }
  return eta;
}
const truthBySeq = new Map(recorded.get("skyarm/plant/truth").map((r) => [String(r.msg.header.seq), r.msg]));
const estimateByState = new Map(recorded.get("skyarm/observer/estimate").map((r) => [String(r.msg.header.state_seq), r.msg]));

const sameBytes = (a, b) => a.length === b.length && a.every((v, i) => v === b[i]);
const near = (a, b, tol, what) => {
  if (!(Math.abs(a - b) <= tol)) fail(`${what}: ${a} vs ${b} (tolerance ${tol})`);
};

// Relayed states: bytes and decoding equal the recording's.
const stateReader = readers.get("skyarm/plant/state");
let statesMatched = 0;
for (const { bytes: b } of received.get("skyarm/plant/state")) {
  if (!stateReader) { fail("no state schema advertised"); break; }
  const msg = stateReader.readMessage(b);
  const candidates = statesBySeq.get(String(msg.header.seq));
  if (!candidates) { fail(`state seq ${msg.header.seq} is not in the recording`); continue; }
  const rec = candidates.find((c) => sameBytes(b, c.bytes));
  if (!rec) { fail(`state seq ${msg.header.seq}: relayed bytes differ from every recorded sample of that seq`); continue; }
  const a = JSON.stringify(msg, (k, v) => (typeof v === "bigint" ? v.toString() : v));
  const r = JSON.stringify(rec.msg, (k, v) => (typeof v === "bigint" ? v.toString() : v));
  if (a !== r) fail(`state seq ${msg.header.seq}: decoded message differs from the recording's`);
  statesMatched++;
}
log(`states matched with the recording: ${statesMatched}`);
const minStates = phase === "run" ? 200 : 100;
if (statesMatched < minStates) fail(`only ${statesMatched} relayed states matched (need >= ${minStates})`);

if (phase === "run") {
  // Independent kinematics: quaternions (x, y, z, w).
  const qmul = (a, b) => [
    a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1],
    a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0],
    a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3],
    a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2],
  ];
  const qaxis = (axis, ang) => { const q = [0, 0, 0, Math.cos(ang / 2)]; q[axis] = Math.sin(ang / 2); return q; };
  const rotate = (q, v) => {
    const p = qmul(qmul(q, [v[0], v[1], v[2], 0]), [-q[0], -q[1], -q[2], q[3]]);
    return [p[0], p[1], p[2]];
  };
  const sameRotation = (q, e, what) => {
    const d = Math.abs(q.x * e[0] + q.y * e[1] + q.z * e[2] + q.w * e[3]);
    if (!(Math.abs(d - 1) < 1e-9)) fail(`${what}: quaternion ${JSON.stringify(q)} vs ${e} (|dot| ${d})`);
  };
  const nearVec = (t, e, what) => { near(t.x, e[0], 1e-9, what + ".x"); near(t.y, e[1], 1e-9, what + ".y"); near(t.z, e[2], 1e-9, what + ".z"); };

  const scenes = new Map();
  let withoutReference = 0;  // views drawn before the bridge knew of a reference writer
  for (const { bytes: b, afterReference } of received.get("skyarm/bridge/scene")) {
    const m = JSON.parse(new TextDecoder().decode(b));
    const airframe = m.entities.find((e) => e.id === "airframe");
    if (!airframe) { fail("scene without the airframe entity"); continue; }
    const seq = airframe.metadata.find((kv) => kv.key === "seq")?.value;
    scenes.set(`${airframe.timestamp.sec}.${airframe.timestamp.nsec}`, seq);
    for (const id of ["link1", "link2", "reference", "trails"]) {
      if (m.entities.some((e) => e.id === id)) continue;
      if (id === "reference" && !afterReference) { withoutReference++; continue; }
      fail(`scene without the ${id} entity${id === "reference" ? " after the reference was advertised" : ""}`);
    }
  }
  if (withoutReference > 0) log(`scenes drawn before the bridge discovered the reference's writer: ${withoutReference}`);
  let tfChecked = 0;
  for (const { bytes: b, afterReference } of received.get("skyarm/bridge/tf")) {
    const m = JSON.parse(new TextDecoder().decode(b));
    const tf = new Map(m.transforms.map((t) => [t.child_frame_id, t]));
    const a = tf.get("airframe");
    if (!a) { fail("FrameTransforms without airframe"); continue; }
    const seq = scenes.get(`${a.timestamp.sec}.${a.timestamp.nsec}`);
    if (seq === undefined) continue;  // its scene message was not received
    const rec = stateBySeq.get(seq);
    if (!rec) { fail(`tf of state ${seq}: not in the recording`); continue; }
    const eta = rec.msg.eta;
    const what = `tf of state ${seq}`;
    nearVec(a.translation, [eta[0], eta[1], eta[2]], what + " airframe");
    const qb = qmul(qmul(qaxis(2, eta[5]), qaxis(1, eta[4])), qaxis(0, eta[3]));
    sameRotation(a.rotation, qb, what + " airframe");
    // Planar arm about body y: e(a) = (cos a, 0, -sin a); centre of mass of link j.
    const a1 = eta[6], a2 = eta[6] + eta[7];
    const p1 = [0.5 * linkLength * Math.cos(a1), 0, -0.5 * linkLength * Math.sin(a1)];
    const p2 = [linkLength * Math.cos(a1) + 0.5 * linkLength * Math.cos(a2), 0,
                -linkLength * Math.sin(a1) - 0.5 * linkLength * Math.sin(a2)];
    for (const [name, p, ang] of [["link1", p1, a1], ["link2", p2, a2]]) {
      const t = tf.get(name);
      if (!t) { fail(`${what}: no ${name}`); continue; }
      const w = rotate(qb, p);
      nearVec(t.translation, [eta[0] + w[0], eta[1] + w[1], eta[2] + w[2]], `${what} ${name}`);
      sameRotation(t.rotation, qmul(qb, qaxis(1, ang)), `${what} ${name}`);
    }
    const ref = referenceAt(rec.msg.header.sim_time);
    const tr = tf.get("reference");
    if (!tr && !afterReference) continue;  // drawn before the bridge knew of the reference
    if (ref && tr) nearVec(tr.translation, [ref[0], ref[1], ref[2]], `${what} reference`);
    else fail(`${what}: no reference transform or no recorded segment in force at t = ${rec.msg.header.sim_time}`);
    tfChecked++;
  }
  log(`transforms checked against the recording: ${tfChecked} (the reference from ${segments.length} recorded segment(s))`);
  if (tfChecked < 10) fail(`only ${tfChecked} transforms checked (need >= 10)`);

  const names = ["x", "y", "z", "phi", "theta", "psi", "q1", "q2"];
  let trackingChecked = 0, observerChecked = 0;
  for (const { bytes: b, afterReference } of received.get("skyarm/bridge/tracking")) {
    const m = JSON.parse(new TextDecoder().decode(b));
    const rec = stateBySeq.get(String(m.seq));
    if (!rec) { fail(`tracking of state ${m.seq}: not in the recording`); continue; }
    if (!m.error && !afterReference) continue;  // drawn before the bridge knew of the reference
    const ref = m.error ? referenceAt(rec.msg.header.sim_time) : undefined;
    if (!ref) { fail(`tracking of state ${m.seq}: no error, or no recorded segment in force at its time`); continue; }
    names.forEach((n, i) => near(m.error[n], rec.msg.eta[i] - ref[i], 1e-9, `tracking ${m.seq} error.${n}`));
    if (m.band !== 0.01 || m.neg_band !== -0.01) fail(`tracking ${m.seq}: band ${m.band}, ${m.neg_band}`);
    trackingChecked++;
    if (m.observer_error !== undefined) {
      const s = String(m.observer_state_seq);
      const d = truthBySeq.get(s), e = estimateByState.get(s);
      if (!d || !e) { fail(`observer error of state ${s}: truth or estimate not recorded`); continue; }
      const norm = Math.sqrt(d.delta.reduce((acc, v, i) => acc + (v - e.delta_hat[i]) ** 2, 0));
      near(m.observer_error, norm, 1e-12 * Math.max(1, norm), `observer error of state ${s}`);
      observerChecked++;
    }
  }
  log(`tracking messages checked: ${trackingChecked} (observer error in ${observerChecked})`);
  if (trackingChecked < 10) fail(`only ${trackingChecked} tracking messages checked (need >= 10)`);
  if (observerChecked < 5) fail(`only ${observerChecked} observer errors checked (need >= 5)`);
  if (!unadvertisedState) fail("skyarm/plant/state was not unadvertised after the run's writers left");

  const levels = badStatuses.map((s) => s.level);
  log(`bad client got ${badStatuses.length} status messages: ${badStatuses.map((s) => s.message).join(" | ")}`);
  if (badStatuses.length !== 3 || levels.some((l) => l !== 2)) fail(`bad client: expected 3 status errors, got ${JSON.stringify(levels)}`);
  if (statuses.some((s) => s.level === 2)) fail(`the main client got a status error: ${JSON.stringify(statuses)}`);
}

// The layout: every topic it shows was served by the bridge, every field it plots exists in
// that channel's schema (ros2msg for relayed topics, JSON Schema for the bridge's own).
if (layoutFile && phase === "run") {
  const layout = JSON.parse(fs.readFileSync(layoutFile, "utf8"));
  const refs = [];
  for (const [id, cfg] of Object.entries(layout.configById)) {
    for (const p of cfg.paths ?? []) refs.push([id, p.value]);
    if (cfg.topicPath) refs.push([id, cfg.topicPath]);
    if (cfg.topicToRender) refs.push([id, `"${cfg.topicToRender}"`]);
    for (const t of Object.keys(cfg.topics ?? {})) refs.push([id, `"${t}"`]);
  }
  let checked = 0;
  for (const [panel, ref] of refs) {
    const m = /^"([^"]+)"((?:\.[A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])?)*)$/.exec(ref);
    if (!m) { fail(`layout ${panel}: cannot read the message path ${ref}`); continue; }
    const ch = everAdvertised.get(m[1]);
    if (!ch) { fail(`layout ${panel}: topic ${m[1]} was never served by the bridge`); continue; }
    const fields = m[2].split(".").filter((f) => f).map((f) => f.replace(/\[\d+\]$/, ""));
    if (ch.encoding === "json") {
      let node = JSON.parse(ch.schema);
      for (const f of fields) {
        node = node?.properties?.[f];
        if (node?.type === "array") node = node.items;
      }
      if (!node) fail(`layout ${panel}: ${ref}: not in the JSON Schema of ${m[1]}`);
    } else {
      const defs = parseMsgDef(ch.schema, { ros2: true });
      let def = defs[0];
      for (const [i, f] of fields.entries()) {
        const field = def?.definitions.find((d) => d.name === f);
        if (!field) { fail(`layout ${panel}: ${ref}: no field ${f} in ${m[1]}`); break; }
        def = field.isComplex ? defs.find((d) => d.name === field.type) : undefined;
        if (!def && i < fields.length - 1) { fail(`layout ${panel}: ${ref}: ${f} has no fields`); break; }
      }
    }
    checked++;
  }
  log(`layout: ${checked} message paths checked against the served channels`);
  if (checked < 10) fail(`layout: only ${checked} paths checked`);
}

if (failures > 0) {
  console.error(`client: ${failures} failure(s)`);
  process.exit(1);
}
log("OK");
process.exit(0);
