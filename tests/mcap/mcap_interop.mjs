// Third-party MCAP readers and writers against fovea (CTest mcap.interop, via mcap_interop.sh):
//  1. `fovea run --record` for zstd, lz4 and none; @mcap/core's McapIndexedReader and
//     McapStreamReader (CRCs validated) with @mcap/support's decompress handlers read every
//     message; per-channel counts equal what fovea reports; every CDR message decodes with
//     @foxglove/rosmsg2-serialization over the parsed ros2msg schema, JSON ones parse;
//     PointCloud2 width * height * point_step equals the data length, stamps increase.
//  1b. Ctrl-C: SIGINT to `fovea run --realtime --record` mid-run leaves a complete, indexed file.
//  1c. `fovea sensor` -> `fovea node --record` -> `fovea client --record`: both recordings are
//     complete; the node's has the uniform frames' saliency and plans, the client's the frames,
//     and each its program's statistics on /fovea/stats.
//  2. An MCAP written here by @mcap/core's McapWriter (an organised PointCloud2 in an odd field
//     order, NaN no-returns) imports with `fovea import`; the range image is checked pixel by
//     pixel.
//  3. record -> import: the uniform points of a recorded run of an exported scene (replayed on
//     the scanner's own grid) import into range images equal, pixel for pixel, to the range
//     images of the run's uniform frames (the recording's /fovea/range of those frames).
// usage: node mcap_interop.mjs FOVEA WORK
import { spawn, spawnSync } from "node:child_process";
import fs from "node:fs";
import path from "node:path";
import zlib from "node:zlib";
import { McapIndexedReader, McapStreamReader, McapWriter, TempBuffer } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import { parse } from "@foxglove/rosmsg";
import { MessageReader, MessageWriter } from "@foxglove/rosmsg2-serialization";

const [fovea, work] = process.argv.slice(2);
let failures = 0;
function check(ok, what) {
  if (!ok) {
    failures++;
    console.error(`FAIL: ${what}`);
  }
}
function run(args) {
  const r = spawnSync(fovea, args, { encoding: "utf8", timeout: 120000 });
  if (r.status !== 0) {
    console.error(r.stdout, r.stderr);
    throw new Error(`fovea ${args.join(" ")} exited ${r.status}`);
  }
  return r.stdout;
}

const decompressHandlers = await loadDecompressHandlers();
const readers = new Map();  // schema text -> MessageReader
function decode(schema, data) {
  if (!readers.has(schema.data)) {
    const text = new TextDecoder().decode(schema.data);
    readers.set(schema.data, new MessageReader(parse(text, { ros2: true })));
  }
  return readers.get(schema.data).readMessage(data);
}

// ---------------------------------------------------------------- 1. fovea's recordings
fs.mkdirSync(work, { recursive: true });
const scene = path.join(work, "scene");
run(["export", "0", scene, "--frames", "12", "--width", "450", "--height", "80", "--overwrite"]);
const frames = 12;
for (const compression of ["zstd", "lz4", "none"]) {
  const file = path.join(work, `run_${compression}.mcap`);
  const out = run(["run", scene, "--frames", String(frames), "--quiet", "--realtime", "--record", file,
                   "--record-compression", compression]);
  const m = out.match(/record: .*: (\d+) frames, (\d+) messages in (\d+) chunks.*dropped (\d+) frames, (\d+) messages/);
  check(m !== null, `${compression}: fovea printed its record line`);
  check(m && Number(m[1]) === frames && m[4] === "0" && m[5] === "0", `${compression}: no drops (${m && m[0]})`);
  const written = m ? Number(m[2]) : -1;
  const bytes = fs.readFileSync(file);
  // Expected per topic: frames alternate uniform (even) and zoomed (odd).
  const uniform = Math.ceil(frames / 2), zoomed = Math.floor(frames / 2);
  const expected = {
    "/fovea/points/uniform": uniform, "/fovea/points/zoomed": zoomed, "/fovea/range": frames,
    "/fovea/intensity": frames, "/fovea/saliency": uniform, "/fovea/plan": uniform,
    "/fovea/roi": uniform, "/fovea/stats": frames,
  };

  const indexed = await McapIndexedReader.Initialize({
    readable: {
      size: async () => BigInt(bytes.length),
      read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
    },
    decompressHandlers,
  });
  check(indexed.header.profile === "ros2", `${compression}: profile ros2`);
  check(indexed.chunkIndexes.length > 0, `${compression}: chunk indexes`);
  check([...new Set(indexed.chunkIndexes.map((c) => c.compression))].join() === (compression === "none" ? "" : compression),
        `${compression}: chunk compression`);
  const counts = {};
  const lastStamp = {};
  let total = 0;
  for await (const msg of indexed.readMessages()) {
    const channel = indexed.channelsById.get(msg.channelId);
    const schema = indexed.schemasById.get(channel.schemaId);
    counts[channel.topic] = (counts[channel.topic] ?? 0) + 1;
    total++;
    let value;
    if (channel.messageEncoding === "cdr") {
      check(schema.encoding === "ros2msg", `${channel.topic}: ros2msg schema`);
      value = decode(schema, msg.data);
    } else {
      check(channel.messageEncoding === "json" && schema.encoding === "jsonschema", `${channel.topic}: json`);
      value = JSON.parse(new TextDecoder().decode(msg.data));
      check(typeof value.frame === "number", `${channel.topic}: frame number`);
    }
    if (schema.name === "sensor_msgs/msg/PointCloud2") {
      check(value.width * value.height * value.point_step === value.data.length,
            `${channel.topic}: width * height * point_step = data length`);
      check(value.fields.map((f) => f.name).join() === "x,y,z,intensity,time,line,slot", `${channel.topic}: fields`);
      check(value.header.frame_id === "fovea", `${channel.topic}: frame id`);
      const stamp = value.header.stamp.sec * 1e9 + value.header.stamp.nanosec;
      check(lastStamp[channel.topic] === undefined || stamp > lastStamp[channel.topic], `${channel.topic}: stamps increase`);
      lastStamp[channel.topic] = stamp;
    }
    if (schema.name === "foxglove_msgs/msg/RawImage") {
      check(value.step * value.height === value.data.length, `${channel.topic}: step * height = data length`);
    }
    if (schema.name === "foxglove_msgs/msg/SceneUpdate") {
      check(value.entities.length === 1 && value.entities[0].frame_id === "fovea", `${channel.topic}: one entity`);
    }
    if (schema.name === "foxglove_msgs/msg/FrameTransform") {
      check(value.parent_frame_id === "world" && value.child_frame_id === "fovea", "/tf frames");
    }
  }
  for (const [topic, n] of Object.entries(expected)) {
    check(counts[topic] === n, `${compression}: ${topic} has ${counts[topic]} messages, expected ${n}`);
  }
  check(total === written, `${compression}: indexed reader read ${total}, fovea wrote ${written}`);
  check(indexed.statistics && Number(indexed.statistics.messageCount) === written, `${compression}: statistics`);

  const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  stream.append(bytes);
  let streamed = 0, footer = false, dataEnd = false;
  for (let rec; (rec = stream.nextRecord()); ) {
    if (rec.type === "Message") streamed++;
    if (rec.type === "DataEnd") dataEnd = rec.dataSectionCrc !== 0;
    if (rec.type === "Footer") footer = true;
  }
  check(stream.done(), `${compression}: stream reader reached the end`);
  check(footer && dataEnd, `${compression}: footer and data section CRC`);
  check(streamed === written, `${compression}: stream reader read ${streamed}, fovea wrote ${written}`);
  if (failures === 0) console.log(`${compression}: ${bytes.length} bytes, ${written} messages read by both readers`);
}

// ------------------------------------------------------------------------- 1b. Ctrl-C
{
  const file = path.join(work, "interrupted.mcap");
  fs.rmSync(file, { force: true });
  const child = spawn(fovea, ["run", "0", "--quiet", "--realtime", "--record", file], { stdio: ["ignore", "pipe", "pipe"] });
  let stdout = "";
  child.stdout.on("data", (d) => (stdout += d));
  const exited = new Promise((resolve) => child.on("exit", (code, signal) => resolve({ code, signal })));
  // Interrupt once the first chunks are on disk (bounded wait), well before the 80 frames end.
  for (let i = 0; i < 100 && !(fs.existsSync(file) && fs.statSync(file).size > 2e6); i++) {
    await new Promise((r) => setTimeout(r, 20));
  }
  child.kill("SIGINT");
  const { code } = await exited;
  check(code === 0, `Ctrl-C: fovea run exited ${code}`);
  const m = stdout.match(/record: .*: (\d+) frames, (\d+) messages/);
  check(m !== null && Number(m[1]) < 80, `Ctrl-C: stopped early and closed the recording (${m && m[0]})`);
  const bytes = fs.readFileSync(file);
  const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  stream.append(bytes);
  let n = 0;
  for (let rec; (rec = stream.nextRecord()); ) if (rec.type === "Message") n++;
  check(stream.done() && m && n === Number(m[2]), `Ctrl-C: ${n} messages read, fovea wrote ${m && m[2]}`);
  const indexed = await McapIndexedReader.Initialize({
    readable: { size: async () => BigInt(bytes.length), read: async (o, l) => bytes.subarray(Number(o), Number(o + l)) },
    decompressHandlers,
  });
  check(m && Number(indexed.statistics.messageCount) === Number(m[2]), "Ctrl-C: indexed, statistics complete");
  if (failures === 0) console.log(`Ctrl-C: interrupted recording complete (${n} messages)`);
}

// ------------------------------------------------------------- 1c. node and client
{
  const N = 40;
  const procs = [];
  function start(args, name) {
    const child = spawn(fovea, args, { stdio: ["ignore", "pipe", "pipe"] });
    const p = { child, out: "", name };
    child.stdout.on("data", (d) => (p.out += d));
    child.stderr.on("data", (d) => (p.out += d));
    p.exit = new Promise((resolve) => child.on("exit", (code) => resolve(code)));
    procs.push(p);
    return p;
  }
  async function port(p) {
    for (let i = 0; i < 1000; i++) {  // bounded: 20 s
      const m = p.out.match(/listening (for clients )?on 127\.0\.0\.1:([0-9]+)/);
      if (m) return m[2];
      await new Promise((r) => setTimeout(r, 20));
    }
    throw new Error(`${p.name} did not listen: ${p.out}`);
  }
  const timeout = (ms) => new Promise((r) => setTimeout(() => r("timeout"), ms));
  const nodeFile = path.join(work, "node.mcap"), clientFile = path.join(work, "client.mcap");
  try {
    const sensor = start(["sensor", "--scene", "0", "--listen", "127.0.0.1:0", "--frames", String(N), "--duration", "60",
                          "--scanner-nice", "0"], "sensor");
    const sensorPort = await port(sensor);
    const node = start(["node", "--sensor", `127.0.0.1:${sensorPort}`, "--listen", "127.0.0.1:0", "--frames", String(N),
                        "--duration", "60", "--no-reconnect", "--client-queue", "512", "--record", nodeFile,
                        "--record-compression", "lz4"], "node");
    const nodePort = await port(node);
    const client = start(["client", "--node", `127.0.0.1:${nodePort}`, "--duration", "60", "--record", clientFile], "client");
    for (const p of [sensor, node, client]) {
      const code = await Promise.race([p.exit, timeout(90000)]);
      check(code === 0, `${p.name} exited ${code}: ${p.out.slice(-2000)}`);
    }
    for (const [p, file, topics] of [[node, nodeFile, ["/fovea/points/uniform", "/fovea/points/zoomed", "/fovea/saliency", "/fovea/plan", "/fovea/roi", "/fovea/range"]],
                                     [client, clientFile, ["/fovea/points/uniform", "/fovea/points/zoomed", "/fovea/range", "/fovea/intensity", "/fovea/stats"]]]) {
      const m = p.out.match(/record: .*: (\d+) frames, (\d+) messages.*dropped (\d+) frames, (\d+) messages/);
      check(m !== null && Number(m[1]) > 0, `${p.name}: record line (${m && m[0]})`);
      if (!m) continue;
      const bytes = fs.readFileSync(file);
      const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
      stream.append(bytes);
      const channels = new Map(), schemas = new Map(), counts = {};
      let programStats = null;
      let n = 0;
      for (let rec; (rec = stream.nextRecord()); ) {
        if (rec.type === "Schema") schemas.set(rec.id, rec);
        if (rec.type === "Channel") channels.set(rec.id, rec);
        if (rec.type === "Message") {
          n++;
          const ch = channels.get(rec.channelId);
          counts[ch.topic] = (counts[ch.topic] ?? 0) + 1;
          if (ch.messageEncoding === "cdr") decode(schemas.get(ch.schemaId), rec.data);
          else {
            const v = JSON.parse(new TextDecoder().decode(rec.data));
            if (v[p.name] !== undefined) programStats = v[p.name];
          }
        }
      }
      check(stream.done() && n === Number(m[2]), `${p.name}: ${n} messages read, ${m[2]} written`);
      for (const t of topics) check(counts[t] > 0, `${p.name}: messages on ${t}`);
      check(programStats !== null && typeof programStats === "object", `${p.name}: its statistics on /fovea/stats`);
      if (failures === 0) console.log(`${p.name} --record: ${n} messages (${m[1]} frames, ${m[3]} frames dropped) read and decoded`);
    }
  } finally {
    for (const p of procs) if (p.child.exitCode === null) p.child.kill("SIGKILL");
  }
}

// ------------------------------------------------------------ PNG (16-bit grey) for checks
function readPng16(file) {
  const b = fs.readFileSync(file);
  let at = 8, width = 0, height = 0, depth = 0, colour = 0;
  const idat = [];
  while (at < b.length) {
    const len = b.readUInt32BE(at);
    const type = b.toString("latin1", at + 4, at + 8);
    const data = b.subarray(at + 8, at + 8 + len);
    if (type === "IHDR") {
      width = data.readUInt32BE(0);
      height = data.readUInt32BE(4);
      depth = data[8];
      colour = data[9];
    } else if (type === "IDAT") idat.push(data);
    at += 12 + len;
  }
  if (depth !== 16 || colour !== 0) throw new Error(`${file}: not a 16-bit grey PNG`);
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const bpp = 2, stride = width * bpp;
  const out = Buffer.alloc(height * stride);
  for (let y = 0; y < height; y++) {
    const filter = raw[y * (stride + 1)];
    const line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; x++) {
      const a = x >= bpp ? out[y * stride + x - bpp] : 0;
      const up = y > 0 ? out[(y - 1) * stride + x] : 0;
      const c = x >= bpp && y > 0 ? out[(y - 1) * stride + x - bpp] : 0;
      let v = line[x];
      if (filter === 1) v += a;
      else if (filter === 2) v += up;
      else if (filter === 3) v += (a + up) >> 1;
      else if (filter === 4) {
        const p = a + up - c, pa = Math.abs(p - a), pb = Math.abs(p - up), pc = Math.abs(p - c);
        v += pa <= pb && pa <= pc ? a : pb <= pc ? up : c;
      }
      out[y * stride + x] = v & 0xff;
    }
  }
  const px = new Uint16Array(width * height);
  for (let i = 0; i < px.length; i++) px[i] = out.readUInt16BE(2 * i);
  return { width, height, px };
}

// --------------------------------------------- 2. a PointCloud2 MCAP written by @mcap/core
{
  const pc2 = `std_msgs/Header header
uint32 height
uint32 width
PointField[] fields
bool is_bigendian
uint32 point_step
uint32 row_step
uint8[] data
bool is_dense
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: sensor_msgs/PointField
uint8 INT8    = 1
uint8 UINT8   = 2
uint8 INT16   = 3
uint8 UINT16  = 4
uint8 INT32   = 5
uint8 UINT32  = 6
uint8 FLOAT32 = 7
uint8 FLOAT64 = 8
string name
uint32 offset
uint8 datatype
uint32 count`;
  const writer = new MessageWriter(parse(pc2, { ros2: true }));
  const buffer = new TempBuffer();
  const mcap = new McapWriter({ writable: buffer, chunkSize: 4096 });
  await mcap.start({ profile: "ros2", library: "interop test" });
  const schemaId = await mcap.registerSchema({ name: "sensor_msgs/msg/PointCloud2", encoding: "ros2msg",
                                               data: new TextEncoder().encode(pc2) });
  const channelId = await mcap.registerChannel({ schemaId, topic: "/points", messageEncoding: "cdr", metadata: new Map() });
  const other = await mcap.registerChannel({ schemaId: 0, topic: "/other", messageEncoding: "json", metadata: new Map() });
  // Organised 8 x 4 cloud; window 40 x 20 deg, pixel (r, c) centre at az 20 - 5 (c + 0.5),
  // el 10 - 5 (r + 0.5); range 2 + 0.125 (r * 8 + c) m; pixel (1, 3) a NaN no-return.
  const W = 8, H = 4, step = 20;
  const sweeps = 3;
  const expectedPx = [];
  for (let s = 0; s < sweeps; s++) {
    const data = new Uint8Array(W * H * step);
    const view = new DataView(data.buffer);
    const px = new Uint16Array(W * H);
    for (let r = 0; r < H; r++) {
      for (let c = 0; c < W; c++) {
        const at = (r * W + c) * step;
        const az = ((20 - 5 * (c + 0.5)) * Math.PI) / 180, el = ((10 - 5 * (r + 0.5)) * Math.PI) / 180;
        const range = 2 + 0.125 * (r * W + c) + 0.5 * s;
        const nan = r === 1 && c === 3;
        // Field order: intensity (uint8) @0, z @4, y @8, x @12 (float32), 4 bytes padding.
        view.setUint8(at, 100);
        view.setFloat32(at + 4, nan ? NaN : range * Math.sin(el), true);
        view.setFloat32(at + 8, range * Math.cos(el) * Math.sin(az), true);
        view.setFloat32(at + 12, range * Math.cos(el) * Math.cos(az), true);
        px[r * W + c] = nan ? 0 : Math.round(range / 0.001);
      }
    }
    expectedPx.push(px);
    const msg = writer.writeMessage({
      header: { stamp: { sec: 100 + s, nanosec: 0 }, frame_id: "lidar" },
      height: H, width: W,
      fields: [{ name: "intensity", offset: 0, datatype: 2, count: 1 }, { name: "z", offset: 4, datatype: 7, count: 1 },
               { name: "y", offset: 8, datatype: 7, count: 1 }, { name: "x", offset: 12, datatype: 7, count: 1 }],
      is_bigendian: false, point_step: step, row_step: step * W, data, is_dense: false,
    });
    const t = BigInt(100 + s) * 1000000000n;
    await mcap.addMessage({ channelId, sequence: s, logTime: t, publishTime: t, data: msg });
    await mcap.addMessage({ channelId: other, sequence: s, logTime: t, publishTime: t, data: new TextEncoder().encode("{}") });
  }
  await mcap.end();
  const file = path.join(work, "foreign.mcap");
  fs.writeFileSync(file, buffer.get());
  const dir = path.join(work, "foreign_seq");
  const out = run(["import", file, dir, "--topic", "/points", "--fov-h", "40", "--fov-v", "20", "--az-center", "0", "--el-center", "0", "--width", String(W),
                   "--height", String(H), "--range-unit", "0.001", "--max-range", "60", "--overwrite"]);
  check(/imported 3 PointCloud2 messages/.test(out), `foreign: import output: ${out}`);
  check(/frame rate +1 Hz/.test(out), "foreign: frame rate from the stamps");
  const meta = JSON.parse(fs.readFileSync(path.join(dir, "sequence.json"), "utf8"));
  check(meta.frames === 3 && meta.width === W && meta.height === H, "foreign: sequence.json");
  for (let s = 0; s < sweeps; s++) {
    const img = readPng16(path.join(dir, "range", String(s).padStart(6, "0") + ".png"));
    let same = img.width === W && img.height === H;
    const wrong = [];
    for (let i = 0; i < W * H; i++) {
      if (img.px[i] !== expectedPx[s][i]) wrong.push(`(${Math.floor(i / W)}, ${i % W}) ${img.px[i]} != ${expectedPx[s][i]}`);
    }
    check(same && wrong.length === 0, `foreign: sweep ${s} range image: ${wrong.slice(0, 4).join("; ")}`);
  }
  const bad = spawnSync(fovea, ["import", file, path.join(work, "bad"), "--topic", "/other"], { encoding: "utf8" });
  check(bad.status !== 0 && /not sensor_msgs\/msg\/PointCloud2/.test(bad.stderr), `foreign: a non-PointCloud2 topic is refused: ${bad.stderr}`);
  if (failures === 0) console.log("foreign: McapWriter's PointCloud2 file imported pixel for pixel");
}

// ------------------------------------------------------------------ 3. record -> import
{
  const file = path.join(work, "run_zstd.mcap");
  const bytes = fs.readFileSync(file);
  const reader = await McapIndexedReader.Initialize({
    readable: { size: async () => BigInt(bytes.length), read: async (o, l) => bytes.subarray(Number(o), Number(o + l)) },
    decompressHandlers,
  });
  const uniformStamps = new Set();
  const ranges = new Map();  // stamp -> image
  for await (const msg of reader.readMessages()) {
    const channel = reader.channelsById.get(msg.channelId);
    const schema = reader.schemasById.get(channel.schemaId);
    if (channel.topic === "/fovea/points/uniform") {
      const v = decode(schema, msg.data);
      uniformStamps.add(v.header.stamp.sec * 1e9 + v.header.stamp.nanosec);
    }
    if (channel.topic === "/fovea/range") {
      const v = decode(schema, msg.data);
      ranges.set(v.timestamp.sec * 1e9 + v.timestamp.nanosec, v);
    }
  }
  const images = [...uniformStamps].sort((a, b) => a - b).map((s) => ranges.get(s));
  check(images.length === Math.ceil(frames / 2) && images.every((i) => i !== undefined), "record: a range image per uniform frame");
  const W = images[0].width, H = images[0].height;
  const dir = path.join(work, "reimported");
  run(["import", file, dir, "--topic", "/fovea/points/uniform", "--fov-h", "90", "--fov-v", "62.5", "--az-center", "0",
       "--el-center", "0", "--width", String(W), "--height", String(H), "--range-unit", "0.001", "--max-range", "65",
       "--overwrite"]);
  let valid = 0;
  images.forEach((image, k) => {
    const img = readPng16(path.join(dir, "range", String(k).padStart(6, "0") + ".png"));
    const rec = new DataView(image.data.buffer, image.data.byteOffset, image.data.byteLength);
    const wrong = [];
    for (let i = 0; i < W * H; i++) {
      const want = rec.getUint16(2 * i, true);
      if (want) valid++;
      if (img.px[i] !== want) wrong.push(`(${Math.floor(i / W)}, ${i % W}) ${img.px[i]} != ${want}`);
    }
    check(img.width === W && img.height === H && wrong.length === 0,
          `record -> import: frame ${k}: ${wrong.length} pixels differ: ${wrong.slice(0, 4).join("; ")}`);
  });
  check(valid > 0, "record -> import: the images hold returns");
  if (failures === 0) console.log(`record -> import: ${images.length} uniform frames (${W} x ${H}, ${valid} returns) reproduced exactly`);
}

if (failures > 0) {
  console.error(`mcap.interop: ${failures} failures`);
  process.exit(1);
}
console.log("mcap.interop: passed");
