#!/usr/bin/env node
// Test fixtures for legslam's rosbag2 reader, written by an independent implementation: converts a
// ROS 1 bag (e.g. from `legslam sim`) into ROS 2 recordings — a bare .mcap file, a rosbag2 folder
// of .mcap files, or a rosbag2 folder of sqlite3 .db3 files — using only public npm packages
// (@foxglove/*, @mcap/core) and Debian's lz4, zstd and sqlite3 tools, never legslam's own code,
// so that a bug in legslam's reader is not mirrored by the fixtures. See --help.
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { execFileSync } from "node:child_process";
import { Bag } from "@foxglove/rosbag";
import { FileReader } from "@foxglove/rosbag/node.js";
import { parse } from "@foxglove/rosmsg";
import { MessageWriter } from "@foxglove/rosmsg2-serialization";
import { CdrWriter, EncapsulationKind } from "@foxglove/cdr";
import { McapWriter } from "@mcap/core";
import { ROS2_TYPE, ros2msgText } from "./definitions.mjs";

const USAGE = `usage: node scripts/ros2-fixtures/write.mjs IN.bag OUT [options]
  --format mcap|rosbag2-mcap|rosbag2-sqlite  OUT.mcap file | OUT/ with metadata.yaml and
                            OUT/<name>_0.mcap | OUT/ with metadata.yaml and <name>_0.db3 (default mcap)
  --compression none|lz4|zstd  MCAP chunk compression (LZ4 frame / zstd frame; default none)
  --chunk-size BYTES        MCAP chunk size (default 1048576)
  --no-chunks               unchunked MCAP: messages straight in the data section
  --no-summary              MCAP without summary section, summary offsets or message indexes
  --split-messages N        a new file every N messages (rosbag2 folders)
  --big-endian-topic TOPIC  write this topic with big-endian CDR (repeatable; ROS 1 name)
  --no-leading-slash        topic names without their leading '/'
  --no-definitions          sqlite: no message_definitions table (rosbag2 before Iron: schema 3)
  --metadata-version 5|8    metadata.yaml version (default 8; 5 with --no-definitions)`;
const LIBRARY = "legslam scripts/ros2-fixtures/write.mjs (@mcap/core 2.2.2)";

function die(msg) {
  process.stderr.write(`write.mjs: ${msg}\n`);
  process.exit(2);
}

function parseArgs(argv) {
  const o = { format: "mcap", compression: "none", chunkSize: 1024 * 1024, chunks: true,
    summary: true, split: 0, bigEndian: new Set(), slash: true, definitions: true, metaVersion: 0 };
  const pos = [];
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const val = () => (i + 1 < argv.length ? argv[++i] : die(`${a} needs a value`));
    if (a === "-h" || a === "--help") { console.log(USAGE); process.exit(0); }
    else if (a === "--format") o.format = val();
    else if (a === "--compression") o.compression = val();
    else if (a === "--chunk-size") o.chunkSize = Number(val());
    else if (a === "--no-chunks") o.chunks = false;
    else if (a === "--no-summary") o.summary = false;
    else if (a === "--split-messages") o.split = Number(val());
    else if (a === "--big-endian-topic") o.bigEndian.add(val());
    else if (a === "--no-leading-slash") o.slash = false;
    else if (a === "--no-definitions") o.definitions = false;
    else if (a === "--metadata-version") o.metaVersion = Number(val());
    else if (a.startsWith("-")) die(`unknown option ${a}\n${USAGE}`);
    else pos.push(a);
  }
  if (pos.length !== 2) die(USAGE);
  [o.input, o.output] = pos;
  if (!["mcap", "rosbag2-mcap", "rosbag2-sqlite"].includes(o.format)) die(`bad --format ${o.format}`);
  if (!["none", "lz4", "zstd"].includes(o.compression)) die(`bad --compression ${o.compression}`);
  if (!(o.chunkSize > 0)) die("--chunk-size must be a positive number of bytes");
  if (!Number.isInteger(o.split) || o.split < 0) die("--split-messages must be a positive integer");
  if (o.split && o.format === "mcap") die("--split-messages needs a rosbag2 folder format");
  if (o.format === "rosbag2-sqlite" && (o.compression !== "none" || !o.chunks || !o.summary))
    die("--compression, --no-chunks and --no-summary are MCAP options");
  if (!o.chunks && o.compression !== "none") die("--compression needs chunks");
  if (!o.definitions && o.format !== "rosbag2-sqlite") die("--no-definitions is for rosbag2-sqlite");
  o.metaVersion ||= o.definitions ? 8 : 5;
  if (![5, 8].includes(o.metaVersion)) die("--metadata-version must be 5 or 8");
  if (fs.existsSync(o.output)) die(`${o.output} exists; remove it first`);
  return o;
}

// ---- reading the ROS 1 bag -------------------------------------------------------------------

// Chunks of `legslam sim --lz4` are LZ4 frames (roslz4); Debian's lz4 tool decodes them.
function lz4Decompress(buffer, size) {
  const out = execFileSync("lz4", ["-d", "-c", "-q"], { input: buffer, maxBuffer: size + 1024 });
  if (out.length !== size) throw new Error(`lz4 chunk: ${out.length} bytes, expected ${size}`);
  return new Uint8Array(out.buffer, out.byteOffset, out.length);
}

// Messages in receive-time order. The bag library's heap leaves the order of equal stamps to
// chance, so those are put in connection order (the order the recorder first wrote each topic).
async function* ros1Messages(bag) {
  let group = [];
  const flush = () => group.sort((a, b) => a.connectionId - b.connectionId).splice(0);
  for await (const ev of bag.messageIterator()) {
    const t = BigInt(ev.timestamp.sec) * 1000000000n + BigInt(ev.timestamp.nsec);
    if (group.length && group[0].t !== t) yield* flush();
    group.push({ t, topic: ev.topic, connectionId: ev.connectionId, msg: ev.message });
  }
  yield* flush();
}

// ---- ROS 1 value -> ROS 2 CDR ----------------------------------------------------------------

// Walks the ROS 2 definition, so ROS 1's header.seq drops out; time {sec,nsec} -> {sec,nanosec}.
function toRos2(defs, fields, v1) {
  const out = {};
  for (const f of fields) {
    if (f.isConstant) continue;
    const x = v1[f.name];
    if (x === undefined) throw new Error(`ROS 1 message has no field ${f.name}`);
    const time = f.type === "time" || f.type === "duration";
    const one = (e) => (time ? { sec: e.sec, nanosec: e.nsec } : f.isComplex ? toRos2(defs, defs.get(f.type), e) : e);
    out[f.name] = !f.isArray ? one(x) : time || f.isComplex ? Array.from(x, one) : x;
  }
  return out;
}

// MessageWriter only writes little-endian; big-endian goes through CdrWriter, field by field,
// whose alignment is plain XCDR1's (each primitive to its size from the end of the 4-byte header).
function writeCdr(w, defs, fields, v) {
  const data = fields.filter((f) => !f.isConstant);
  if (data.length === 0) return void w.uint8(0); // ROS 2's dummy member of an empty struct
  for (const f of data) {
    const x = v[f.name];
    const one = (e) => (f.isComplex ? writeCdr(w, defs, defs.get(f.type), e) : writePrimitive(w, f.type, e));
    if (!f.isArray) { one(x); continue; }
    if (f.arrayLength === undefined) w.sequenceLength(x.length);
    if (f.type === "uint8" || f.type === "int8") w.uint8Array(x instanceof Uint8Array ? x : Uint8Array.from(x));
    else for (const e of x) one(e);
  }
}

function writePrimitive(w, type, x) {
  switch (type) {
    case "bool": return w.uint8(x ? 1 : 0);
    case "int8": case "uint8": case "int16": case "uint16": case "int32": case "uint32":
    case "float32": case "float64": case "string": return w[type](x);
    case "int64": case "uint64": return w[type](BigInt(x));
    case "time": case "duration": return w.int32(x.sec).uint32(x.nanosec);
    default: throw new Error(`cannot write ${type}`);
  }
}

function makeTopic(conn, o) {
  const ros2Type = ROS2_TYPE[conn.type];
  if (!ros2Type) return undefined;
  const text = ros2msgText(ros2Type);
  const parsed = parse(text, { ros2: true });
  const defs = new Map(parsed.map((d) => [d.name, d.definitions]));
  const root = parsed[0].definitions;
  const bigEndian = o.bigEndian.has(conn.topic);
  const le = new MessageWriter(parsed);
  return {
    name: o.slash ? conn.topic : conn.topic.replace(/^\//, ""), ros2Type, text,
    bigEndian, count: 0,
    serialize(msg1) {
      const msg = toRos2(defs, root, msg1);
      if (!bigEndian) return le.writeMessage(msg);
      const w = new CdrWriter({ kind: EncapsulationKind.CDR_BE });
      writeCdr(w, defs, root, msg);
      return w.data;
    },
  };
}

// ---- outputs ---------------------------------------------------------------------------------

class FileWritable { // @mcap/core's IWritable over a plain file
  constructor(file) { this.fd = fs.openSync(file, "w"); this.pos = 0n; }
  position() { return this.pos; }
  async write(buf) {
    for (let off = 0; off < buf.byteLength;) off += fs.writeSync(this.fd, buf, off);
    this.pos += BigInt(buf.byteLength);
  }
  close() { fs.closeSync(this.fd); }
}

// Standard frames from Debian's tools; zstd is told the size so the frame header carries it,
// as a ZSTD_compress() frame would.
const COMPRESSORS = {
  lz4: (data) => execFileSync("lz4", ["-c", "-q"], { input: data, maxBuffer: 2 * data.length + 65536 }),
  zstd: (data) => execFileSync("zstd", ["-c", "-q", `--stream-size=${data.length}`],
    { input: data, maxBuffer: 2 * data.length + 65536 }),
};

class McapOut {
  constructor(file, o, distro) { this.file = file; this.o = o; this.distro = distro; this.ids = new Map(); this.schemas = new Map(); }
  async open(topics) {
    const o = this.o;
    this.writable = new FileWritable(this.file);
    const index = o.summary; // --no-summary: nothing after DataEnd but the footer
    this.w = new McapWriter({
      writable: this.writable, useChunks: o.chunks, chunkSize: o.chunkSize,
      useStatistics: index, useSummaryOffsets: index, repeatSchemas: index, repeatChannels: index,
      useChunkIndex: index, useMessageIndex: index, useAttachmentIndex: index, useMetadataIndex: index,
      compressChunk: o.compression === "none" ? undefined : (data) => {
        const out = COMPRESSORS[o.compression](data);
        return { compression: o.compression, compressedData: new Uint8Array(out.buffer, out.byteOffset, out.length) };
      },
    });
    await this.w.start({ profile: "ros2", library: LIBRARY });
    if (this.distro) await this.w.addMetadata({ name: "rosbag2", metadata: new Map([["ros_distro", this.distro]]) });
    for (const t of topics) await this.addTopic(t);
  }
  async addTopic(t) { // as rosbag2: one schema per type, named by the full type, encoding ros2msg
    if (!this.schemas.has(t.ros2Type)) this.schemas.set(t.ros2Type, await this.w.registerSchema({
      name: t.ros2Type, encoding: "ros2msg", data: new TextEncoder().encode(t.text) }));
    const schemaId = this.schemas.get(t.ros2Type);
    this.ids.set(t, await this.w.registerChannel({ topic: t.name, messageEncoding: "cdr", schemaId,
      metadata: new Map([["offered_qos_profiles", ""]]) }));
  }
  async write(t, time, data, sequence) {
    await this.w.addMessage({ channelId: this.ids.get(t), sequence, logTime: time, publishTime: time, data });
  }
  async close() { await this.w.end(); this.writable.close(); }
}

const sql = (s) => `'${String(s).replaceAll("'", "''")}'`;

// The tables rosbag2's sqlite3 plugin creates (schema 4 since Iron; 3 before, with no definitions
// or type hashes), filled by piping one SQL transaction into Debian's sqlite3.
class SqliteOut {
  constructor(file, o) { this.file = file; this.o = o; this.ids = new Map(); this.types = new Set(); }
  async open(topics) {
    this.sqlFile = path.join(fs.mkdtempSync(path.join(os.tmpdir(), "ros2fx-")), "fill.sql");
    this.fd = fs.openSync(this.sqlFile, "w");
    const d = this.o.definitions;
    const hash = d ? ",type_description_hash TEXT NOT NULL" : "";
    this.put(`BEGIN TRANSACTION;
CREATE TABLE schema(schema_version INTEGER PRIMARY KEY,ros_distro TEXT NOT NULL);
CREATE TABLE metadata(id INTEGER PRIMARY KEY,metadata_version INTEGER NOT NULL,metadata TEXT NOT NULL);
CREATE TABLE topics(id INTEGER PRIMARY KEY,name TEXT NOT NULL,type TEXT NOT NULL,serialization_format TEXT NOT NULL,offered_qos_profiles TEXT NOT NULL${hash});
${d ? `CREATE TABLE message_definitions(id INTEGER PRIMARY KEY,topic_type TEXT NOT NULL,encoding TEXT NOT NULL,encoded_message_definition TEXT NOT NULL,type_description_hash TEXT NOT NULL);\n` : ""}CREATE TABLE messages(id INTEGER PRIMARY KEY,topic_id INTEGER NOT NULL,timestamp INTEGER NOT NULL,data BLOB NOT NULL);
CREATE INDEX timestamp_idx ON messages (timestamp ASC);
INSERT INTO schema VALUES(${d ? 4 : 3},${sql(d ? "jazzy" : "humble")});
`);
    for (const t of topics) await this.addTopic(t);
  }
  put(s) { fs.writeSync(this.fd, s); }
  async addTopic(t) {
    const id = this.ids.size + 1;
    this.ids.set(t, id);
    const hash = this.o.definitions ? ",''" : "";
    this.put(`INSERT INTO topics VALUES(${id},${sql(t.name)},${sql(t.ros2Type)},'cdr',''${hash});\n`);
    if (!this.o.definitions || this.types.has(t.ros2Type)) return; // one definition per type
    this.types.add(t.ros2Type);
    this.put(`INSERT INTO message_definitions VALUES(${this.types.size},${sql(t.ros2Type)},'ros2msg',${sql(t.text)},'');\n`);
  }
  async write(t, time, data) {
    this.put(`INSERT INTO messages(topic_id,timestamp,data) VALUES(${this.ids.get(t)},${time},X'${Buffer.from(data).toString("hex")}');\n`);
  }
  async close(metadataText) {
    this.put(`INSERT INTO metadata VALUES(1,${this.o.metaVersion},${sql(metadataText)});\nCOMMIT;\n`);
    fs.closeSync(this.fd);
    const input = fs.openSync(this.sqlFile, "r");
    execFileSync("sqlite3", ["-bail", this.file], { stdio: [input, "inherit", "inherit"] });
    fs.closeSync(input);
    fs.rmSync(path.dirname(this.sqlFile), { recursive: true });
  }
}

// What `ros2 bag record` writes next to the files (version 5: Humble; 8: Jazzy).
function metadataYaml(o, storage, topics, files) {
  const v8 = o.metaVersion >= 8;
  const total = files.reduce((n, f) => n + f.count, 0);
  const start = files.reduce((m, f) => (f.count && f.start < m ? f.start : m), files[0].start);
  const end = files.reduce((m, f) => (f.count && f.end > m ? f.end : m), start);
  const lines = ["rosbag2_bagfile_information:", `  version: ${o.metaVersion}`,
    `  storage_identifier: ${storage}`, "  duration:", `    nanoseconds: ${end - start}`,
    "  starting_time:", `    nanoseconds_since_epoch: ${start}`, `  message_count: ${total}`,
    "  topics_with_message_count:"];
  for (const t of topics) {
    lines.push("    - topic_metadata:", `        name: ${t.name}`, `        type: ${t.ros2Type}`,
      "        serialization_format: cdr", '        offered_qos_profiles: ""');
    if (v8) lines.push('        type_description_hash: ""');
    lines.push(`      message_count: ${t.count}`);
  }
  lines.push('  compression_format: ""', '  compression_mode: ""', "  relative_file_paths:");
  for (const f of files) lines.push(`    - ${f.name}`);
  lines.push("  files:");
  for (const f of files) {
    lines.push(`    - path: ${f.name}`, "      starting_time:", `        nanoseconds_since_epoch: ${f.start}`,
      "      duration:", `        nanoseconds: ${f.end - f.start}`, `      message_count: ${f.count}`);
  }
  if (v8) lines.push("  custom_data: ~", "  ros_distro: jazzy");
  return lines.join("\n") + "\n";
}

async function main() {
  const o = parseArgs(process.argv.slice(2));
  const fileReader = new FileReader(o.input);
  const bag = new Bag(fileReader, { decompress: { lz4: lz4Decompress } });
  await bag.open();

  // One ROS 2 topic per ROS 1 topic name (a bag may hold several connections of one topic).
  const topics = new Map();
  for (const conn of bag.connections.values()) {
    if (topics.has(conn.topic)) continue;
    const t = makeTopic(conn, o);
    if (!t) process.stderr.write(`write.mjs: skipping ${conn.topic}: no ROS 2 conversion for ${conn.type}\n`);
    topics.set(conn.topic, t);
  }
  const converted = [...topics.values()].filter(Boolean);
  for (const b of o.bigEndian) if (!topics.get(b)) die(`--big-endian-topic ${b}: no such converted topic`);

  const folder = o.format !== "mcap";
  const base = path.basename(path.resolve(o.output));
  const ext = o.format === "rosbag2-sqlite" ? "db3" : "mcap";
  if (folder) fs.mkdirSync(o.output, { recursive: true });
  const files = [];
  const newFile = async () => {
    const name = folder ? `${base}_${files.length}.${ext}` : path.basename(o.output);
    const file = folder ? path.join(o.output, name) : o.output;
    const out = ext === "db3" ? new SqliteOut(file, o) : new McapOut(file, o, folder ? (o.metaVersion >= 8 ? "jazzy" : "humble") : undefined);
    await out.open(converted); // rosbag2 creates every known topic in each split file
    files.push({ name, out, count: 0, start: 0n, end: 0n });
  };
  await newFile();

  const sequence = new Map(); // per channel, running on across split files
  for await (const m of ros1Messages(bag)) {
    const t = topics.get(m.topic);
    if (!t) continue;
    let f = files[files.length - 1];
    if (o.split && f.count === o.split) { await newFile(); f = files[files.length - 1]; }
    const seq = (sequence.get(t) ?? 0) + 1;
    sequence.set(t, seq);
    await f.out.write(t, m.t, t.serialize(m.msg), seq);
    if (f.count === 0) f.start = m.t;
    f.end = m.t;
    f.count++;
    t.count++;
  }
  await fileReader.close();
  const storage = ext === "db3" ? "sqlite3" : "mcap";
  const meta = folder ? metadataYaml(o, storage, converted, files) : "";
  for (const f of files) await f.out.close(meta);
  if (folder) fs.writeFileSync(path.join(o.output, "metadata.yaml"), meta);
  const summary = converted.map((t) => `${t.name} ${t.count}${t.bigEndian ? " (big-endian)" : ""}`).join(", ");
  process.stderr.write(`write.mjs: ${o.output}: ${files.length} file(s), ${summary}\n`);
}

main().catch((e) => die(e.stack ?? String(e)));
