// CTest foxglove.client: Foxglove's own client library (@foxglove/ws-protocol's FoxgloveClient
// over the `ws` package) against the real `fovea run --foxglove`. Checks the handshake with
// both subprotocol names, serverInfo first, every JSON channel's messages against
// @foxglove/schemas' JSON Schemas (ajv), PointCloud2 decoded by @foxglove/rosmsg2-
// serialization, user input on /fovea/user_input steering the plan, refusals naming the field,
// unsubscribe, and a client that stops reading while another keeps its rate; then the same
// topics and user input through `fovea node --foxglove` with `fovea sensor`.
// usage: node client_test.mjs --fovea FOVEA --work DIR
import { spawn } from "node:child_process";
import { createRequire } from "node:module";
import path from "node:path";
import { parseArgs } from "node:util";

const { values: args } = parseArgs({ options: { fovea: { type: "string" }, work: { type: "string" } } });
const require = createRequire(path.join(path.resolve(args.work), "node_modules", "x.js"));
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");
const Ajv = require("ajv");
const foxgloveSchemas = require("@foxglove/schemas/jsonschema");
const { parse: parseMessageDefinition } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");

let failures = 0;
function check(ok, what) {
  console.log(`${ok ? "ok  " : "FAIL"} ${what}`);
  if (!ok) failures++;
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
async function waitFor(pred, ms, what) {
  const end = Date.now() + ms;
  while (Date.now() < end) {
    if (pred()) return true;
    await sleep(20);
  }
  check(false, `timed out after ${ms} ms waiting for ${what}`);
  return false;
}

// ---- start fovea run ------------------------------------------------------------------------
const frames = 900;  // at the scene's frame rate, longer than the test needs; killed at the end
const fovea = spawn(args.fovea, ["run", "2", "--foxglove", "127.0.0.1:0", "--http", "127.0.0.1:0", "--realtime", "--quiet",
                                 "--frames", String(frames)], { stdio: ["ignore", "pipe", "pipe"] });
let stdout = "";
fovea.stdout.on("data", (d) => (stdout += d));
fovea.stderr.on("data", (d) => process.stderr.write(d));
const hardStop = setTimeout(() => { console.log("FAIL whole test timed out"); fovea.kill("SIGKILL"); process.exit(1); }, 240000);
await waitFor(() => /foxglove: ws:\/\/\S+/.test(stdout) && /viewer: http:\/\/\S+/.test(stdout), 20000, "fovea to print its addresses");
const url = stdout.match(/foxglove: (ws:\/\/\S+)/)[1];
console.log(`fovea serves ${url}`);

function connect(subprotocol) {
  const ws = new WebSocket(url, [subprotocol]);
  const ops = [];
  ws.on("message", (data, isBinary) => { if (!isBinary) ops.push(JSON.parse(data.toString()).op); });
  const client = new FoxgloveClient({ ws });
  const state = { ws, client, ops, channels: new Map(), statuses: [], serverInfo: null, open: false };
  client.on("open", () => (state.open = true));
  client.on("serverInfo", (info) => (state.serverInfo = info));
  client.on("advertise", (channels) => channels.forEach((c) => state.channels.set(c.id, c)));
  client.on("status", (s) => state.statuses.push(s));
  client.on("error", (e) => console.log(`client error: ${e}`));
  return state;
}

// ---- the browser viewer serves the same run at the same time --------------------------------
const viewerUrl = stdout.match(/viewer: (http:\/\/\S+)/)[1];
const page = await fetch(viewerUrl);
check(page.status === 200, `the live viewer's page is served beside Foxglove (${page.status})`);
const snapshots = await new Promise((resolve) => {
  const ws = new WebSocket(viewerUrl.replace("http:", "ws:") + "ws");
  let n = 0;
  ws.on("message", (_d, isBinary) => { if (isBinary && ++n === 3) { ws.close(); resolve(n); } });
  ws.on("error", () => resolve(n));
  setTimeout(() => { ws.close(); resolve(n); }, 10000);
});
check(snapshots === 3, `the live viewer streams snapshots of the same run (${snapshots})`);

// ---- handshake, both names ------------------------------------------------------------------
const a = connect("foxglove.websocket.v1");
const b = connect("foxglove.sdk.v1");
await waitFor(() => a.open && b.open, 5000, "both clients to connect");
check(a.ws.protocol === "foxglove.websocket.v1", `subprotocol foxglove.websocket.v1 accepted (${a.ws.protocol})`);
check(b.ws.protocol === "foxglove.sdk.v1", `subprotocol foxglove.sdk.v1 accepted (${b.ws.protocol})`);
await waitFor(() => a.channels.size >= 9 && b.channels.size >= 9, 5000, "the channels");
check(a.ops[0] === "serverInfo" && b.ops[0] === "serverInfo", `serverInfo first (${a.ops[0]}, ${b.ops[0]})`);
check(a.serverInfo?.capabilities?.includes("clientPublish"), "serverInfo has capability clientPublish");
check(JSON.stringify(a.serverInfo?.supportedEncodings) === '["json"]', "supportedEncodings json");

const refused = await new Promise((resolve) => {
  const ws = new WebSocket(url, ["some.other.protocol"]);
  ws.on("open", () => { ws.close(); resolve("opened"); });
  ws.on("unexpected-response", (_req, res) => resolve(`HTTP ${res.statusCode}`));
  ws.on("error", (e) => resolve(`error ${e.message}`));
});
check(refused === "HTTP 400", `an unknown subprotocol is refused (${refused})`);

// ---- subscribe to everything on client a ----------------------------------------------------
const byTopic = new Map([...a.channels.values()].map((c) => [c.topic, c]));
const messages = new Map();  // topic -> [{timestamp, data}]
const subTopic = new Map();
for (const c of a.channels.values()) {
  const sub = a.client.subscribe(c.id);
  subTopic.set(sub, c.topic);
  messages.set(c.topic, []);
}
a.client.on("message", ({ subscriptionId, timestamp, data }) => {
  const topic = subTopic.get(subscriptionId);
  messages.get(topic)?.push({ timestamp, data: new Uint8Array(data.buffer, data.byteOffset, data.byteLength).slice(), at: Date.now() });
});
await waitFor(() => (messages.get("/fovea/plan")?.length ?? 0) >= 6 && (messages.get("/fovea/points/zoomed")?.length ?? 0) >= 6,
              20000, "plans and zoomed point clouds");

// ---- JSON channels against @foxglove/schemas ------------------------------------------------
const ajv = new Ajv({ strict: false, allErrors: true });
const decoder = new TextDecoder();
for (const c of a.channels.values()) {
  if (c.encoding !== "json") continue;
  check(c.schemaEncoding === "jsonschema", `${c.topic}: schemaEncoding jsonschema`);
  const short = c.schemaName.replace(/^foxglove\./, "");
  const reference = c.schemaName.startsWith("foxglove.") ? foxgloveSchemas[short] : JSON.parse(c.schema);
  check(reference !== undefined, `${c.topic}: ${c.schemaName} is a @foxglove/schemas schema`);
  if (!reference) continue;
  if (c.schemaName.startsWith("foxglove.")) {
    check(JSON.stringify(JSON.parse(c.schema)) === JSON.stringify(reference),
          `${c.topic}: the advertised schema is @foxglove/schemas' ${c.schemaName}`);
  }
  const validate = ajv.compile(reference);
  const got = messages.get(c.topic);
  let bad = 0;
  for (const m of got) {
    if (!validate(JSON.parse(decoder.decode(m.data)))) {
      if (bad++ === 0) console.log(`  ${c.topic}: ${ajv.errorsText(validate.errors)}`);
    }
  }
  check(got.length > 0 && bad === 0, `${c.topic}: ${got.length} messages validate against ${c.schemaName}`);
}

// ---- PointCloud2 in CDR ---------------------------------------------------------------------
for (const topic of ["/fovea/points/uniform", "/fovea/points/zoomed"]) {
  const c = byTopic.get(topic);
  check(c?.encoding === "cdr" && c?.schemaEncoding === "ros2msg" && c?.schemaName === "sensor_msgs/msg/PointCloud2",
        `${topic}: cdr, ros2msg, sensor_msgs/msg/PointCloud2`);
  const reader = new MessageReader(parseMessageDefinition(c.schema, { ros2: true }));
  let last = -1n, ok = true, sizes = true, count = 0, fields = "";
  for (const m of messages.get(topic)) {
    const cloud = reader.readMessage(m.data);
    const stamp = BigInt(cloud.header.stamp.sec) * 1000000000n + BigInt(cloud.header.stamp.nanosec);
    if (stamp <= last) ok = false;
    last = stamp;
    if (cloud.width * cloud.height * cloud.point_step !== cloud.data.length) sizes = false;
    fields = cloud.fields.map((f) => f.name).join(" ");
    count++;
  }
  check(count > 0 && sizes, `${topic}: ${count} clouds decode, width * height * point_step == data length`);
  check(ok, `${topic}: stamps increase`);
  check(fields === "x y z intensity time line slot", `${topic}: fields ${fields}`);
}

// ---- user input: an ROI changes the next plan's line elevations -----------------------------
function planElevations(m) {
  const update = JSON.parse(decoder.decode(m.data));
  return update.entities[0].lines.map((l) => {
    const p = l.points[0];
    return (Math.atan2(p.z, Math.hypot(p.x, p.y)) * 180) / Math.PI;
  });
}
const input = a.client.advertise({ topic: "/fovea/user_input", encoding: "json", schemaName: "fovea.UserInput" });
const send = (obj) => a.client.sendMessage(input, new TextEncoder().encode(JSON.stringify(obj)));
const statusCount = () => a.statuses.length;
let n = statusCount();
send({ roi: { top_deg: "high", bottom_deg: 0 } });
await waitFor(() => statusCount() > n, 5000, "a refusal");
check(a.statuses[n]?.level === 2 && /roi\.top_deg/.test(a.statuses[n]?.message), `bad field refused by name: ${a.statuses[n]?.message}`);
n = statusCount();
send({ roi: { top_deg: 80, bottom_deg: 70 } });
await waitFor(() => statusCount() > n, 5000, "a refusal");
check(a.statuses[n]?.level === 2 && /band/.test(a.statuses[n]?.message), `band outside the field refused: ${a.statuses[n]?.message}`);
const before = messages.get("/fovea/plan").at(-1);
const top = 12, bottom = -8;
n = statusCount();
send({ roi: { top_deg: top, bottom_deg: bottom } });
await waitFor(() => statusCount() > n, 5000, "the acceptance");
check(a.statuses[n]?.level === 0 && /accepted/.test(a.statuses[n]?.message), `ROI accepted: ${a.statuses[n]?.message}`);
const acceptedAt = Date.now();
// The third plan to arrive after the acceptance: one queued before the status (texts go first)
// may still arrive after it.
const plansAfter = (list, t) => list.filter((m) => m.at > t);
await waitFor(() => plansAfter(messages.get("/fovea/plan"), acceptedAt).length >= 3, 20000, "plans after the ROI");
const after = plansAfter(messages.get("/fovea/plan"), acceptedAt)[2];
const els = after ? planElevations(after) : [];
const inBand = els.length > 0 && els.every((e) => e <= top + 1e-6 && e >= bottom - 1e-6);
check(inBand, `the next plan's ${els.length} lines lie in ${bottom}..${top} deg (${els.slice(0, 3).map((e) => e.toFixed(2))}...)`);
check(JSON.stringify(planElevations(before)) !== JSON.stringify(els), "the plan's line elevations changed");
n = statusCount();
send({ withdraw: true });
await waitFor(() => statusCount() > n, 5000, "the withdrawal");
check(a.statuses[n]?.level === 0, `withdraw accepted: ${a.statuses[n]?.message}`);

// ---- bad client messages get a status naming what was wrong ---------------------------------
n = statusCount();
a.ws.send(JSON.stringify({ op: "frobnicate" }));
a.ws.send(JSON.stringify({ op: "subscribe", subscriptions: [{ id: 999, channelId: 4242 }] }));
a.ws.send(JSON.stringify({ op: "advertise", channels: [{ id: 77, topic: "/elsewhere", encoding: "json", schemaName: "x" }] }));
await waitFor(() => statusCount() >= n + 3, 5000, "three errors");
const texts = a.statuses.slice(n).map((s) => s.message);
check(/unknown op 'frobnicate'/.test(texts[0]), `unknown op: ${texts[0]}`);
check(/channel 4242 is not advertised/.test(texts[1]), `wrong channel id: ${texts[1]}`);
check(/\/elsewhere/.test(texts[2]), `topic clients may not publish on: ${texts[2]}`);

// ---- unsubscribe stops the flow -------------------------------------------------------------
const rangeSub = [...subTopic.entries()].find(([, t]) => t === "/fovea/range")[0];
a.client.unsubscribe(rangeSub);
await sleep(500);  // messages already on the way
const countAfter = messages.get("/fovea/range").length;
await sleep(1000);
check(messages.get("/fovea/range").length === countAfter, `unsubscribe stops /fovea/range (${countAfter} then ${messages.get("/fovea/range").length})`);
check(messages.get("/fovea/intensity").at(-1).at > Date.now() - 500, "other subscriptions keep flowing");

// ---- a client that never reads: drops and a warning; the other keeps its rate ---------------
for (const c of b.channels.values()) b.client.subscribe(c.id);
await sleep(300);
b.ws._socket.pause();  // stop reading: the kernel's buffers fill, then the server's queue
const zoomedBefore = messages.get("/fovea/points/zoomed").length;
const stallStart = Date.now();
const droppedNow = () => {
  const last = messages.get("/fovea/stats").at(-1);
  return last ? JSON.parse(decoder.decode(last.data)).counters["foxglove.dropped_slow_client"] : 0;
};
await waitFor(() => droppedNow() > 0, 60000, "drops for the client that does not read");
await sleep(1000);
const stallS = (Date.now() - stallStart) / 1000;
const rate = (messages.get("/fovea/points/zoomed").length - zoomedBefore) / stallS;
const rateBefore = (() => {
  const z = messages.get("/fovea/points/zoomed").filter((m) => m.at < stallStart);
  return (z.length - 1) / ((z.at(-1).at - z[0].at) / 1000);
})();
check(droppedNow() > 0, `drops counted in /fovea/stats (${droppedNow()} after ${stallS.toFixed(1)} s not reading)`);
check(rate > 0.7 * rateBefore, `the reading client keeps its rate while the other stalls (${rate.toFixed(1)} vs ${rateBefore.toFixed(1)} zoomed clouds/s)`);
b.ws._socket.resume();
await waitFor(() => b.statuses.some((s) => s.level === 1 && /dropping/.test(s.message)), 20000, "the slow client's warning");
check(b.statuses.some((s) => s.level === 1 && /dropping/.test(s.message)),
      `the slow client is warned: ${b.statuses.find((s) => s.level === 1)?.message}`);

a.ws.close();
b.ws.close();
fovea.kill("SIGTERM");
await new Promise((r) => fovea.on("exit", r));

// ---- fovea node --foxglove: the same topics; user input goes to the node as a client's -----
function start(argv, pattern, what) {
  const child = spawn(args.fovea, argv, { stdio: ["ignore", "pipe", "pipe"] });
  const out = { text: "", child };
  child.stdout.on("data", (d) => (out.text += d));
  child.stderr.on("data", (d) => process.stderr.write(d));
  return waitFor(() => pattern.test(out.text), 20000, what).then(() => out);
}
const sensor = await start(["sensor", "--listen", "127.0.0.1:0", "--scene", "2", "--frames", "1500"],
                           /listening on \S+/, "the sensor");
const sensorAt = sensor.text.match(/listening on (\S+)/)[1];
const node = await start(["node", "--sensor", sensorAt, "--foxglove", "127.0.0.1:0", "--duration", "60"],
                         /foxglove: ws:\/\/\S+/, "the node's Foxglove address");
const nodeUrl = node.text.match(/foxglove: (ws:\/\/\S+)/)[1];
const nws = new WebSocket(nodeUrl, ["foxglove.sdk.v1"]);
const nc = new FoxgloveClient({ ws: nws });
const nodePlans = [], nodeStatuses = [], nodeTopics = new Map();
let nodeServerInfo = null;
nc.on("serverInfo", (i) => (nodeServerInfo = i));
nc.on("status", (st) => nodeStatuses.push(st));
nc.on("advertise", (cs) => cs.forEach((c) => nodeTopics.set(nc.subscribe(c.id), c.topic)));
const nodeCounts = {};
nc.on("message", ({ subscriptionId, data }) => {
  const t = nodeTopics.get(subscriptionId);
  nodeCounts[t] = (nodeCounts[t] ?? 0) + 1;
  if (t === "/fovea/plan") nodePlans.push({ at: Date.now(), data: new Uint8Array(data.buffer, data.byteOffset, data.byteLength).slice() });
});
await waitFor(() => nodePlans.length >= 2 && (nodeCounts["/fovea/points/zoomed"] ?? 0) >= 2, 30000, "the node's plans and clouds");
check(nodeServerInfo?.capabilities?.includes("clientPublish"), "fovea node: serverInfo has clientPublish");
check(nodeTopics.size === 9, `fovea node: ${nodeTopics.size} channels subscribed`);
const nodeInput = nc.advertise({ topic: "/fovea/user_input", encoding: "json", schemaName: "fovea.UserInput" });
const nodeSend = (obj) => nc.sendMessage(nodeInput, new TextEncoder().encode(JSON.stringify(obj)));
nodeSend({ roi: { top_deg: 80, bottom_deg: 70 } });
await waitFor(() => nodeStatuses.length >= 1, 10000, "the node's answer");
check(nodeStatuses[0]?.level === 2 && /band/.test(nodeStatuses[0]?.message), `fovea node refuses a band outside the field: ${nodeStatuses[0]?.message}`);
nodeSend({ roi: { top_deg: top, bottom_deg: bottom } });
await waitFor(() => nodeStatuses.length >= 2, 10000, "the node's answer");
check(nodeStatuses[1]?.level === 0 && /accepted/.test(nodeStatuses[1]?.message), `fovea node accepts the ROI: ${nodeStatuses[1]?.message}`);
const nodeAccepted = Date.now();
// The sixth plan after the acceptance: the node's publishing worker holds up to four.
await waitFor(() => plansAfter(nodePlans, nodeAccepted).length >= 6, 30000, "node plans after the ROI");
const nodeAfter = plansAfter(nodePlans, nodeAccepted)[5];
const nodeEls = nodeAfter ? planElevations(nodeAfter) : [];
check(nodeEls.length > 0 && nodeEls.every((e) => e <= top + 1e-6 && e >= bottom - 1e-6),
      `fovea node: the next plan's ${nodeEls.length} lines lie in ${bottom}..${top} deg`);
nws.close();
for (const c of [node.child, sensor.child]) {
  c.kill("SIGTERM");
  await new Promise((r) => (c.exitCode !== null ? r() : c.on("exit", r)));
}
clearTimeout(hardStop);
console.log(failures === 0 ? "foxglove.client: all checks passed" : `foxglove.client: ${failures} FAILED`);
process.exit(failures === 0 ? 0 : 1);
