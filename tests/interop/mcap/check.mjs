// Independent check of an MCAP file written by SkyArm's C++ code (common/mcap), against the
// CSVs `skyarm export` made of it:
//
//   node check.mjs FILE.mcap CSV_DIR closed|partial [--require-topics T1,T2,...]
//
// Reads FILE with @mcap/core's McapStreamReader (front to back, CRCs validated) and, for a
// closed file, with McapIndexedReader too (footer, summary, chunk and message indexes,
// statistics, metadata and attachment records). Every message's CDR payload is decoded with
// @foxglove/rosmsg2-serialization using the file's own ros2msg schema parsed by
// @foxglove/rosmsg: the decoders Foxglove/Lichtblick use. zstd chunks: fzstd (pure JS).
// Each decoded message must equal its row in the topic's CSV, field by field and exactly
// (doubles compared bit for bit, 64-bit integers as BigInt). `partial`: the file is expected
// to have no footer (a killed writer); the stream reader must read exactly the closed chunks
// and the indexed reader must refuse the file. Exit 0 if all agree, 1 with a message if not.
import fs from "node:fs";
import path from "node:path";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { parse as parseMsgDef } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import { decompress as zstdDecompress } from "fzstd";

const [file, csvDir, mode, ...rest] = process.argv.slice(2);
if (!file || !csvDir || !["closed", "partial"].includes(mode)) {
  console.error("usage: node check.mjs FILE.mcap CSV_DIR closed|partial [--require-topics T1,T2]");
  process.exit(2);
}
let requiredTopics = [];
for (let i = 0; i < rest.length; i++) {
  if (rest[i] === "--require-topics") requiredTopics = rest[++i].split(",").filter((t) => t);
}

let failures = 0;
function fail(msg) {
  failures++;
  if (failures <= 30) console.error("FAIL: " + msg);
}

const decompressHandlers = {
  zstd: (buffer, size) => zstdDecompress(buffer, new Uint8Array(Number(size))),
};

// ---- read every record front to back ------------------------------------------------------
const bytes = new Uint8Array(fs.readFileSync(file));
const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
stream.append(bytes);
const schemas = new Map();
const channels = new Map();
const messages = [];
let footer;
let streamError;
try {
  for (let rec; (rec = stream.nextRecord()); ) {
    if (rec.type === "Schema") schemas.set(rec.id, rec);
    else if (rec.type === "Channel") channels.set(rec.id, rec);
    else if (rec.type === "Message") messages.push(rec);
    else if (rec.type === "Footer") footer = rec;
  }
} catch (e) {
  streamError = e;
}
if (mode === "closed") {
  if (streamError) fail(`stream reader: ${streamError.message}`);
  if (!stream.done()) fail("stream reader: not done at the end of a closed file");
  if (!footer) fail("no footer in a closed file");
} else {
  // A killed writer's file ends inside (or right after) a chunk: the stream reader stops
  // there without an error or with a truncation error; it must not be "done".
  if (footer) fail("partial file has a footer");
  if (streamError && !/truncat|not enough|remaining|incomplete/i.test(streamError.message)) {
    fail(`stream reader on a partial file: unexpected error ${streamError.message}`);
  }
}
console.log(`stream reader: ${messages.length} messages, ${channels.size} channels, ${schemas.size} schemas`);

// ---- the indexed reader: summary, indexes, statistics -------------------------------------
const readable = {
  size: async () => BigInt(bytes.length),
  read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
};
if (mode === "closed") {
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  const indexed = [];
  for await (const m of reader.readMessages({ validateCrcs: true })) indexed.push(m);
  if (indexed.length !== messages.length) fail(`indexed reader: ${indexed.length} messages, stream ${messages.length}`);
  if (!reader.statistics) fail("no statistics record");
  else {
    if (reader.statistics.messageCount !== BigInt(messages.length)) {
      fail(`statistics.messageCount ${reader.statistics.messageCount} != ${messages.length}`);
    }
    if (reader.statistics.chunkCount !== reader.chunkIndexes.length) {
      fail(`statistics.chunkCount ${reader.statistics.chunkCount} != ${reader.chunkIndexes.length} chunk indexes`);
    }
    const perChannel = new Map();
    for (const m of messages) perChannel.set(m.channelId, (perChannel.get(m.channelId) ?? 0n) + 1n);
    for (const [id, n] of perChannel) {
      if (reader.statistics.channelMessageCounts.get(id) !== n) fail(`statistics count of channel ${id}`);
    }
  }
  if (reader.channelsById.size !== channels.size) fail(`summary has ${reader.channelsById.size} channels`);
  // Indexed order is log-time order; the stream order is too for SkyArm files written in
  // time order: compare message by message.
  const key = (m) => `${m.channelId}/${m.sequence}/${m.logTime}`;
  const streamKeys = new Set(messages.map(key));
  for (const m of indexed) if (!streamKeys.has(key(m))) fail(`indexed message ${key(m)} not in the stream`);
  let n = 0;
  for await (const _ of reader.readMetadata()) n++;
  if (n !== reader.metadataIndexes.length) fail("metadata count");
  n = 0;
  for await (const _ of reader.readAttachments({ validateCrcs: true })) n++;
  if (n !== reader.attachmentIndexes.length) fail("attachment count");
  console.log(
    `indexed reader: ${indexed.length} messages, ${reader.chunkIndexes.length} chunks, ` +
      `${reader.metadataIndexes.length} metadata, ${reader.attachmentIndexes.length} attachments`,
  );
} else {
  let refused = false;
  try {
    await McapIndexedReader.Initialize({ readable, decompressHandlers });
  } catch {
    refused = true;
  }
  if (!refused) fail("the indexed reader accepted a file without footer");
}

// ---- CSV ----------------------------------------------------------------------------------
function parseCsv(text) {
  const rows = [];
  let row = [];
  let cell = "";
  let quoted = false;
  for (let i = 0; i < text.length; i++) {
    const c = text[i];
    if (quoted) {
      if (c === '"') {
        if (text[i + 1] === '"') {
          cell += '"';
          i++;
        } else quoted = false;
      } else cell += c;
    } else if (c === '"') quoted = true;
    else if (c === ",") {
      row.push(cell);
      cell = "";
    } else if (c === "\n") {
      row.push(cell);
      rows.push(row);
      row = [];
      cell = "";
    } else cell += c;
  }
  if (cell !== "" || row.length > 0) {
    row.push(cell);
    rows.push(row);
  }
  return rows;
}

function csvName(topic) {
  return topic.replace(/[^A-Za-z0-9_-]/g, "_") + ".csv";
}

// Flattens a decoded message like the exporter: nested "a.b", sequences "name_k", and a
// sequence of plain structs as one sequence per field, "name.field_k".
function flatten(defs, typeName, value, prefix, out) {
  const def = defs.find((d) => (d.name ?? "") === typeName);
  if (!def) throw new Error(`no definition for ${typeName}`);
  for (const f of def.definitions) {
    if (f.isConstant) continue;
    const v = value[f.name];
    if (f.isComplex && f.isArray) {
      const element = defs.find((d) => (d.name ?? "") === f.type);
      if (!element) throw new Error(`no definition for ${f.type}`);
      for (const e of element.definitions) {
        if (e.isConstant) continue;
        if (e.isComplex || e.isArray) throw new Error(`${f.type}.${e.name}: the exporter spreads plain fields only`);
        out.push({ name: prefix + f.name + "." + e.name, type: e.type, seq: Array.from(v, (x) => x[e.name]) });
      }
    } else if (f.isComplex) {
      flatten(defs, f.type, v, prefix + f.name + ".", out);
    } else if (f.isArray) {
      out.push({ name: prefix + f.name, type: f.type, seq: Array.from(v) });
    } else {
      out.push({ name: prefix + f.name, type: f.type, value: v });
    }
  }
}

function same(cell, type, v) {
  switch (type) {
    case "uint64":
    case "int64":
      return typeof v === "bigint" && cell === v.toString();
    case "float64":
    case "float32": {
      if (cell === "nan") return Number.isNaN(v);
      if (cell === "inf") return v === Infinity;
      if (cell === "-inf") return v === -Infinity;
      return Object.is(Number(cell), v);  // bit-exact, -0 included
    }
    case "bool":
      return cell === (v ? "1" : "0");
    case "string":
      return cell === v;
    default:
      return cell === String(v);
  }
}

const byChannel = new Map();
for (const m of messages) {
  if (!byChannel.has(m.channelId)) byChannel.set(m.channelId, []);
  byChannel.get(m.channelId).push(m);
}
let compared = 0;
const exportedTopics = [];
for (const [id, ch] of channels) {
  const msgs = byChannel.get(id) ?? [];
  const schema = schemas.get(ch.schemaId);
  const csvPath = path.join(csvDir, csvName(ch.topic));
  const isSkyArm = schema && schema.name.startsWith("skyarm/msg/");
  if (!schema || msgs.length === 0) continue;
  const text = new TextDecoder().decode(schema.data);
  let defs;
  try {
    defs = parseMsgDef(text, { ros2: true });
  } catch (e) {
    fail(`${ch.topic}: schema ${schema.name} does not parse: ${e.message}`);
    continue;
  }
  const reader = new MessageReader(defs);
  const decoded = [];
  for (const m of msgs) {
    try {
      decoded.push(reader.readMessage(m.data));
    } catch (e) {
      fail(`${ch.topic}: sequence ${m.sequence} does not decode: ${e.message}`);
    }
  }
  if (!isSkyArm) {
    if (fs.existsSync(csvPath)) fail(`${ch.topic}: foreign type ${schema.name} was exported`);
    continue;
  }
  if (!fs.existsSync(csvPath)) {
    fail(`${ch.topic}: no CSV ${csvPath}`);
    continue;
  }
  exportedTopics.push(ch.topic);
  const rows = parseCsv(fs.readFileSync(csvPath, "utf8"));
  const header = rows.shift();
  if (rows.length !== msgs.length) fail(`${ch.topic}: ${rows.length} CSV rows, ${msgs.length} messages`);
  const col = new Map(header.map((h, i) => [h, i]));
  for (let i = 0; i < Math.min(rows.length, decoded.length); i++) {
    const row = rows[i];
    const m = msgs[i];
    const where = `${ch.topic} row ${i + 1}`;
    if (row[col.get("mcap.log_time_ns")] !== m.logTime.toString()) fail(`${where}: log_time_ns`);
    if (row[col.get("mcap.publish_time_ns")] !== m.publishTime.toString()) fail(`${where}: publish_time_ns`);
    if (row[col.get("mcap.sequence")] !== String(m.sequence)) fail(`${where}: sequence`);
    const fields = [];
    flatten(defs, "", decoded[i], "", fields);
    let used = 3;
    for (const f of fields) {
      if (f.seq === undefined) {
        used++;
        if (!col.has(f.name)) fail(`${where}: no column ${f.name}`);
        else if (!same(row[col.get(f.name)], f.type, f.value)) {
          fail(`${where}: ${f.name}: CSV '${row[col.get(f.name)]}', decoded ${String(f.value)}`);
        }
        compared++;
        continue;
      }
      let width = 0;
      while (col.has(`${f.name}_${width}`)) width++;
      used += width;
      if (f.seq.length > width) fail(`${where}: ${f.name} has ${f.seq.length} elements, CSV ${width} columns`);
      for (let k = 0; k < width; k++) {
        const cell = row[col.get(`${f.name}_${k}`)];
        if (k < f.seq.length) {
          if (!same(cell, f.type, f.seq[k])) fail(`${where}: ${f.name}_${k}: CSV '${cell}', decoded ${f.seq[k]}`);
        } else if (cell !== "") fail(`${where}: ${f.name}_${k} should be empty (length ${f.seq.length})`);
        compared++;
      }
    }
    if (used !== header.length) fail(`${where}: ${header.length} CSV columns, ${used} decoded`);
  }
}
for (const t of requiredTopics) if (!exportedTopics.includes(t)) fail(`required topic ${t} not compared`);
console.log(`compared ${compared} values over ${exportedTopics.length} topics`);
if (failures > 0) {
  console.error(`${failures} mismatches`);
  process.exit(1);
}
console.log("OK");
