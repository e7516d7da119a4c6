#!/usr/bin/env node
// Round-trip check of the fixtures write.mjs makes: reads each ROS 2 recording back with readers
// that write.mjs does not use for writing (@mcap/core's McapStreamReader and McapIndexedReader,
// Debian's sqlite3, lz4 and zstd, rosmsg2-serialization's MessageReader), and compares every
// message with the ROS 1 bag it came from: counts per topic, receive times, field values.
//   node scripts/ros2-fixtures/check.mjs IN.bag OUT [OUT...]   (OUT: a .mcap file or a rosbag2 folder)
import fs from "node:fs";
import path from "node:path";
import { execFileSync } from "node:child_process";
import YAML from "yaml";
import { Bag } from "@foxglove/rosbag";
import { FileReader } from "@foxglove/rosbag/node.js";
import { parse } from "@foxglove/rosmsg";
import { MessageReader, MessageWriter } from "@foxglove/rosmsg2-serialization";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { MSGS, ROS2_TYPE } from "./definitions.mjs";

const tool = (cmd) => (buf, size) => {
  const out = execFileSync(cmd, ["-d", "-c", "-q"], { input: buf, maxBuffer: Number(size) + 65536 });
  if (out.length !== Number(size)) throw new Error(`${cmd}: ${out.length} bytes, expected ${size}`);
  return new Uint8Array(out.buffer, out.byteOffset, out.length);
};
const DECOMPRESS = { lz4: tool("lz4"), zstd: tool("zstd") };
const slash = (name) => "/" + name.replace(/^\//, "");

let failures = 0;
function fail(where, msg) {
  if (++failures <= 20) console.log(`  FAIL ${where}: ${msg}`);
}

async function readRos1(file) {
  const fileReader = new FileReader(file);
  const bag = new Bag(fileReader, { decompress: { lz4: tool("lz4") } });
  await bag.open();
  const byTopic = new Map();
  for await (const ev of bag.messageIterator()) {
    const t = BigInt(ev.timestamp.sec) * 1000000000n + BigInt(ev.timestamp.nsec);
    if (!byTopic.has(slash(ev.topic))) byTopic.set(slash(ev.topic), Object.assign([], { type: bag.connections.get(ev.connectionId).type }));
    byTopic.get(slash(ev.topic)).push({ t, msg: ev.message });
  }
  await fileReader.close();
  return byTopic;
}

// The ROS 2 value must hold what the ROS 1 one did, less header.seq, with time's nsec as nanosec.
function same(v1, v2, where) {
  if (ArrayBuffer.isView(v2) || Array.isArray(v2)) {
    if (v1?.length !== v2.length) return fail(where, `length ${v2.length} != ROS 1 ${v1?.length}`);
    for (let i = 0; i < v2.length; i++) {
      if (typeof v2[i] === "object") same(v1[i], v2[i], `${where}[${i}]`);
      else if (!Object.is(v1[i], v2[i])) return fail(`${where}[${i}]`, `${v2[i]} != ROS 1 ${v1[i]}`);
    }
  } else if (v2 !== null && typeof v2 === "object") {
    const k2 = Object.keys(v2);
    const k1 = Object.keys(v1 ?? {}).filter((k) => !(k === "seq" && where.endsWith(".header")));
    const map = (k) => (k === "nanosec" && "nsec" in v1 ? "nsec" : k);
    if (k1.join() !== k2.map(map).join()) fail(where, `fields ${k2} != ROS 1 ${k1}`);
    for (const k of k2) same(v1?.[map(k)], v2[k], `${where}.${k}`);
  } else if (!Object.is(v1, v2)) fail(where, `${v2} != ROS 1 ${v1}`);
}

// All records of a file in file order, through the streaming reader; also what the chunks hold.
function streamMcap(file, info) {
  const reader = new McapStreamReader({ includeChunks: true, decompressHandlers: DECOMPRESS, validateCrcs: true });
  reader.append(fs.readFileSync(file));
  const schemas = new Map(), channels = new Map(), messages = [], kinds = {};
  for (let r; (r = reader.nextRecord());) {
    kinds[r.type] = (kinds[r.type] ?? 0) + 1;
    if (r.type === "Header") info.header = `${r.profile} / ${r.library}`;
    if (r.type === "Header" && r.profile !== "ros2") fail(file, `profile ${r.profile}`);
    if (r.type === "Schema") schemas.set(r.id, r);
    if (r.type === "Channel") channels.set(r.id, r);
    if (r.type === "Chunk") info.compression.add(r.compression || "none");
    if (r.type === "Message") {
      const ch = channels.get(r.channelId), sc = schemas.get(ch.schemaId);
      if (ch.messageEncoding !== "cdr" || sc.encoding !== "ros2msg") fail(file, `encodings ${ch.messageEncoding}/${sc.encoding}`);
      if (r.publishTime !== r.logTime) fail(file, "publish_time != log_time");
      messages.push({ topic: ch.topic, type: sc.name, text: new TextDecoder().decode(sc.data), t: r.logTime, seq: r.sequence, data: r.data });
    }
  }
  if (!reader.done()) fail(file, "stream reader did not reach the end magic");
  info.unchunked = kinds.Chunk ? 0 : messages.length; // write.mjs chunks all messages or none
  (info.records ??= []).push(Object.entries(kinds).map(([k, n]) => `${k} ${n}`).join(", "));
  return messages;
}

// The index, where there is one: the indexed reader must find the same messages.
async function indexedMcap(file, messages, info) {
  const fd = await fs.promises.open(file);
  const readable = { size: async () => BigInt((await fd.stat()).size),
    read: async (off, len) => { const b = Buffer.alloc(Number(len)); await fd.read(b, 0, Number(len), Number(off)); return b; } };
  try {
    const r = await McapIndexedReader.Initialize({ readable, decompressHandlers: DECOMPRESS });
    let n = 0;
    for await (const m of r.readMessages({ validateCrcs: true })) n++; // eslint-disable-line no-unused-vars
    // The index only covers chunks: messages outside chunks are for a linear reader to find.
    const chunked = messages.length - info.unchunked;
    if (n !== chunked) fail(file, `indexed reader: ${n} messages, stream reader ${chunked} in chunks`);
    if (r.statistics && r.statistics.messageCount !== BigInt(messages.length)) fail(file, "statistics.messageCount");
    info.index = `summary: ${r.chunkIndexes.length} chunk indexes, statistics ${r.statistics ? "yes" : "no"}`;
  } catch (e) {
    info.index = `no usable summary (indexed reader: ${e.message})`;
  } finally { await fd.close(); }
}

function sqliteJson(file, query) {
  const out = execFileSync("sqlite3", ["-json", "-readonly", file, query], { maxBuffer: 4 << 30 }).toString();
  return out.trim() ? JSON.parse(out) : [];
}

function readDb3(file, info) {
  const count = execFileSync("sqlite3", [file, "select count(*) from messages"]).toString().trim();
  const tables = sqliteJson(file, "select name from sqlite_master where type='table' order by name").map((r) => r.name);
  const [schema] = sqliteJson(file, "select * from schema");
  info.header = `schema_version ${schema.schema_version} (${schema.ros_distro}), tables ${tables.join(" ")}`;
  const defs = new Map(tables.includes("message_definitions")
    ? sqliteJson(file, "select topic_type, encoding, encoded_message_definition from message_definitions")
      .map((d) => { if (d.encoding !== "ros2msg") fail(file, `definition encoding ${d.encoding}`); return [d.topic_type, d.encoded_message_definition]; })
    : []);
  const rows = sqliteJson(file, "select t.name, t.type, t.serialization_format as f, cast(m.timestamp as text) as t, hex(m.data) as hex " +
    "from messages m join topics t on t.id = m.topic_id order by m.id");
  if (Number(count) !== rows.length) fail(file, `count(*) ${count} != ${rows.length} rows`);
  return rows.map((r) => {
    if (r.f !== "cdr") fail(file, `serialization_format ${r.f}`);
    // Without a definitions table (pre-Iron) the text comes from definitions.mjs, like a reader's built-ins.
    return { topic: r.name, type: r.type, text: defs.get(r.type) ?? null, t: BigInt(r.t), data: Buffer.from(r.hex, "hex") };
  });
}

const textOf = (type) => { // fallback for db3 files without message_definitions
  const own = MSGS[type.replace("/msg/", "/")];
  const deps = Object.entries(MSGS).map(([n, t]) => `${"=".repeat(80)}\nMSG: ${n}\n${t}`);
  return [own, ...deps].join("\n");
};

async function checkOutput(out, ros1) {
  const info = { compression: new Set() };
  let messages = [];
  const fileCounts = [];
  if (fs.statSync(out).isDirectory()) {
    const meta = YAML.parse(fs.readFileSync(path.join(out, "metadata.yaml"), "utf8")).rosbag2_bagfile_information;
    info.meta = `metadata.yaml v${meta.version}, ${meta.storage_identifier}, ${meta.relative_file_paths.length} file(s)`;
    for (const [i, rel] of meta.relative_file_paths.entries()) {
      const file = path.join(out, rel);
      const part = meta.storage_identifier === "sqlite3" ? readDb3(file, info) : streamMcap(file, info);
      if (meta.storage_identifier === "mcap") await indexedMcap(file, part, info);
      const f = meta.files[i];
      if (f.path !== rel || f.message_count !== part.length) fail(rel, `files[${i}] says ${f.path} ${f.message_count}, has ${part.length}`);
      if (part.length && (BigInt(f.starting_time.nanoseconds_since_epoch) !== part[0].t ||
          BigInt(f.duration.nanoseconds) !== part.at(-1).t - part[0].t)) fail(rel, "files[] starting_time/duration");
      fileCounts.push(part.length);
      messages = messages.concat(part);
    }
    if (meta.message_count !== messages.length) fail(out, `message_count ${meta.message_count} != ${messages.length}`);
    for (const tm of meta.topics_with_message_count) {
      const n = messages.filter((m) => m.topic === tm.topic_metadata.name).length;
      if (n !== tm.message_count || tm.topic_metadata.serialization_format !== "cdr") fail(out, `${tm.topic_metadata.name}: ${tm.message_count} in metadata, ${n} in files`);
    }
    if (messages.length && (BigInt(meta.starting_time.nanoseconds_since_epoch) !== messages[0].t ||
        BigInt(meta.duration.nanoseconds) !== messages.at(-1).t - messages[0].t)) fail(out, "starting_time/duration");
  } else {
    messages = streamMcap(out, info);
    await indexedMcap(out, messages, info);
    fileCounts.push(messages.length);
  }

  // Receive-time order across the whole recording; per topic the k-th message is ROS 1's k-th.
  const readers = new Map(), next = new Map(), endian = new Map(), lastSeq = new Map();
  for (let i = 1; i < messages.length; i++) if (messages[i].t < messages[i - 1].t) { fail(out, `message ${i} out of time order`); break; }
  for (const m of messages) {
    const topic1 = slash(m.topic), list = ros1.get(topic1);
    if (!list) { fail(out, `topic ${m.topic} not in the ROS 1 bag`); continue; }
    const k = next.get(topic1) ?? 0;
    next.set(topic1, k + 1);
    if (m.seq !== undefined && lastSeq.has(m.topic) && m.seq !== lastSeq.get(m.topic) + 1) fail(m.topic, `sequence ${m.seq} after ${lastSeq.get(m.topic)}`);
    lastSeq.set(m.topic, m.seq);
    if (k >= list.length) continue;
    if (m.t !== list[k].t) fail(`${m.topic}#${k}`, `time ${m.t} != ROS 1 ${list[k].t}`);
    if (!readers.has(m.type)) {
      const defs = parse(m.text ?? textOf(m.type), { ros2: true });
      readers.set(m.type, { reader: new MessageReader(defs), writer: new MessageWriter(defs) });
    }
    const { reader, writer } = readers.get(m.type);
    const kind = m.data[1] === 1 ? "LE" : m.data[1] === 0 ? "BE" : `kind ${m.data[1]}`;
    if (m.data[0] !== 0 || m.data[2] !== 0 || m.data[3] !== 0) fail(`${m.topic}#${k}`, "encapsulation header");
    endian.set(m.topic, kind);
    const v2 = reader.readMessage(m.data);
    if (reader.lastReadHadTrailingBytes()) fail(`${m.topic}#${k}`, "trailing bytes after the message");
    // XCDR1 alignment does not depend on the byte order: a big-endian message is exactly as long.
    if (kind === "BE" && writer.writeMessage(v2).length !== m.data.length) fail(`${m.topic}#${k}`, "big-endian length != little-endian");
    same(list[k].msg, v2, `${m.topic}#${k}`);
  }
  const counts = [];
  for (const [topic1, list] of ros1) {
    const n = next.get(topic1) ?? 0;
    if (!ROS2_TYPE[list.type]) { counts.push(`${topic1} skipped (${list.type})`); continue; }
    if (n !== list.length) fail(out, `${topic1}: ${n} messages, ROS 1 ${list.length}`);
    counts.push(`${topic1} ${n}/${list.length}`);
  }
  console.log(`${out}\n  ${info.meta ?? "bare .mcap"}; files ${fileCounts.join("+")} msgs`);
  console.log(`  ${info.header}`);
  if (info.records) console.log(`  records: ${info.records.join(" | ")}; chunk compression: ${[...info.compression].join(",") || "no chunks"}`);
  if (info.index) console.log(`  ${info.index}`);
  console.log(`  CDR: ${[...endian].map(([t, e]) => `${t} ${e}`).join(", ")}`);
  console.log(`  counts (out/ROS 1): ${counts.join(", ")}`);
}

const [bagFile, ...outs] = process.argv.slice(2);
if (!bagFile || outs.length === 0) {
  console.error("usage: node scripts/ros2-fixtures/check.mjs IN.bag OUT [OUT...]");
  process.exit(2);
}
const ros1 = await readRos1(bagFile);
let passed = 0, failed = 0;
for (const out of outs) {
  const before = failures;
  try { await checkOutput(out, ros1); } catch (e) { fail(out, e.stack); }
  if (failures === before) passed++; else { failed++; console.log(`  -> ${out} FAILED`); }
}
console.log(`check: ${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
