// An independent reader's verdict on a recording: reads FILE.mcap with
// @mcap/core (the reference TypeScript library; viewer/package-lock.json
// pins it) twice, as an indexed reader (footer, summary, chunk indexes,
// message indexes: how Foxglove seeks) and as a stream reader over every
// record with CRC checks, and decodes every message with protobufjs from
// its channel's schema, a FileDescriptorSet that must hold its imports.
//
//   node read_with_mcap_core.cjs FILE.mcap [--expect-topic TOPIC]... [--expect-no-prefix P]
// Prints one summary line per topic; exits 1 naming the first problem.
"use strict";
const fs = require("fs");
const path = require("path");
const nm = path.join(__dirname, "..", "..", "viewer", "node_modules");
const { McapIndexedReader, McapStreamReader } = require(path.join(nm, "@mcap", "core"));
const { crc32 } = require(path.join(nm, "@foxglove", "crc"));
const { decompress } = require(path.join(nm, "fzstd"));
const protobuf = require(path.join(nm, "protobufjs"));
require(path.join(nm, "protobufjs", "ext", "descriptor"));

function fail(msg) {
  console.error(`read_with_mcap_core: ${msg}`);
  process.exit(1);
}

const args = process.argv.slice(2);
const file = args.shift();
if (!file) fail("usage: read_with_mcap_core.cjs FILE.mcap [--expect-topic T]... [--expect-no-prefix P]");
const expectTopics = [], noPrefixes = [];
while (args.length) {
  const a = args.shift();
  if (a === "--expect-topic") expectTopics.push(args.shift());
  else if (a === "--expect-no-prefix") noPrefixes.push(args.shift());
  else fail(`unknown argument ${a}`);
}

const bytes = new Uint8Array(fs.readFileSync(file));
const readable = {
  size: async () => BigInt(bytes.length),
  read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
};
const decompressHandlers = {
  zstd: (data, size) => {
    const out = decompress(data, new Uint8Array(Number(size)));
    if (out.length !== Number(size)) fail(`zstd chunk gave ${out.length} bytes, not ${size}`);
    return out;
  },
};

// One protobufjs type per schema, from its FileDescriptorSet alone.
function typeOf(schema) {
  if (schema.encoding !== "protobuf") fail(`schema ${schema.name}: encoding ${schema.encoding}`);
  const set = protobuf.descriptor.FileDescriptorSet.decode(schema.data);
  const files = new Set(set.file.map((f) => f.name));
  for (const f of set.file)
    for (const dep of f.dependency || [])
      if (!files.has(dep)) fail(`schema ${schema.name}: ${f.name} imports ${dep}, not in the set`);
  const root = protobuf.Root.fromDescriptor(set);
  const type = root.lookupType(schema.name);
  if (!type) fail(`schema ${schema.name}: no such message in its descriptor set`);
  return type;
}

(async () => {
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  if (!reader.statistics) fail("no Statistics record");
  if (reader.chunkIndexes.length === 0) fail("no chunk index");
  // DataEnd's CRC covers every byte before it.
  if (reader.dataSectionCrc === undefined) fail("DataEnd carries no CRC");
  const dataCrc = crc32(bytes.subarray(0, Number(reader.dataEndOffset)));
  if (dataCrc !== reader.dataSectionCrc) fail(`data section CRC ${dataCrc} != ${reader.dataSectionCrc}`);

  const types = new Map();
  for (const [id, schema] of reader.schemasById) types.set(id, typeOf(schema));
  const perTopic = new Map();
  let indexed = 0, lastTime = -1n;
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    const ch = reader.channelsById.get(m.channelId);
    if (!ch) fail(`message on unknown channel ${m.channelId}`);
    if (m.logTime < lastTime) fail("indexed messages out of log-time order");
    lastTime = m.logTime;
    const type = types.get(ch.schemaId);
    if (!type) fail(`channel ${ch.topic}: no schema ${ch.schemaId}`);
    let decoded;
    try {
      decoded = type.decode(m.data);
    } catch (e) {
      fail(`${ch.topic} message ${m.sequence}: ${e.message}`);
    }
    const err = type.verify(decoded);
    if (err) fail(`${ch.topic} message ${m.sequence}: ${err}`);
    const t = perTopic.get(ch.topic) || { count: 0, bytes: 0, schema: type.fullName };
    t.count += 1;
    t.bytes += m.data.length;
    perTopic.set(ch.topic, t);
    indexed += 1;
  }
  if (BigInt(indexed) !== reader.statistics.messageCount)
    fail(`indexed reader found ${indexed} messages, statistics say ${reader.statistics.messageCount}`);

  // Every record in file order, CRCs checked.
  const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  stream.append(bytes);
  const ops = new Map();
  let streamed = 0, sawFooter = false;
  for (let r; (r = stream.nextRecord()); ) {
    ops.set(r.type, (ops.get(r.type) || 0) + 1);
    if (r.type === "Message") streamed += 1;
    if (r.type === "Footer") sawFooter = true;
  }
  if (!stream.done()) fail("stream reader did not reach the end");
  if (!sawFooter) fail("no footer in the stream");
  if (streamed !== indexed) fail(`stream reader found ${streamed} messages, indexed ${indexed}`);
  for (const need of ["Header", "Schema", "Channel", "Message", "MessageIndex", "ChunkIndex",
                      "Statistics", "SummaryOffset", "DataEnd"])
    if (!ops.get(need)) fail(`no ${need} record`);

  for (const topic of expectTopics)
    if (!perTopic.has(topic)) fail(`no message on ${topic}`);
  for (const p of noPrefixes)
    for (const topic of perTopic.keys()) if (topic.startsWith(p)) fail(`unexpected topic ${topic}`);
  for (const [topic, t] of [...perTopic].sort())
    console.log(`${topic} ${t.schema} ${t.count} messages ${t.bytes} bytes`);
  console.log(`ok: ${indexed} messages, ${reader.chunkIndexes.length} chunks, ` +
              `${reader.schemasById.size} schemas, ${reader.channelsById.size} channels`);
})().catch((e) => fail(e.stack || e.message));
