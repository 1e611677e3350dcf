// Reads an MCAP file with the format's own TypeScript reader (@mcap/core, through its summary and indexes),
// parses every schema with @foxglove/omgidl-parser and decodes every message with
// @foxglove/omgidl-serialization: what Foxglove and Lichtblick do when they open a recording.
//   node mcap_check.mjs FILE [--dump N] [--seek START_NS END_NS]
// Prints one JSON object: the summary as read (schemas, channels with metadata, statistics, attachments,
// metadata), messages decoded per topic, and with --dump the first N decoded messages of every channel (bigint
// as strings), with --seek the log times of the messages readMessages() returns for that range.
import { open } from "node:fs/promises";
import { McapIndexedReader } from "@mcap/core";
import zstd from "@foxglove/wasm-zstd";
import idl from "@foxglove/omgidl-parser";
import ser from "@foxglove/omgidl-serialization";

const [file, ...rest] = process.argv.slice(2);
const dump = rest.includes("--dump") ? Number(rest[rest.indexOf("--dump") + 1]) : 0;
const seek = rest.includes("--seek") ? rest.slice(rest.indexOf("--seek") + 1, rest.indexOf("--seek") + 3).map(BigInt) : null;

await zstd.isLoaded;
const handle = await open(file, "r");
const readable = {
  size: async () => BigInt((await handle.stat()).size),
  read: async (offset, length) => {
    const buffer = new Uint8Array(Number(length));
    const { bytesRead } = await handle.read(buffer, 0, buffer.length, Number(offset));
    if (bytesRead !== buffer.length) throw new Error(`short read at ${offset}`);
    return buffer;
  },
};
const reader = await McapIndexedReader.Initialize({
  readable,
  decompressHandlers: { zstd: (buffer, size) => new Uint8Array(zstd.decompress(buffer, Number(size))) },
});
// JSON of a decoded value: 64-bit integers as decimal strings, typed arrays (sequences of numbers) as arrays.
const plain = (v) =>
  JSON.parse(JSON.stringify(v, (_, x) => (typeof x === "bigint" ? x.toString() : ArrayBuffer.isView(x) ? Array.from(x) : x)));
const out = {
  profile: reader.header.profile,
  library: reader.header.library,
  schemas: [...reader.schemasById.values()].map((s) => ({ id: s.id, name: s.name, encoding: s.encoding })),
  channels: [...reader.channelsById.values()].map((c) => ({ id: c.id, topic: c.topic, schemaId: c.schemaId,
    messageEncoding: c.messageEncoding, metadata: Object.fromEntries(c.metadata) })),
  statistics: plain(reader.statistics),
  chunks: reader.chunkIndexes.length,
  attachments: [],
  metadata: [],
  decoded: {},
  samples: {},
};
for (const a of reader.attachmentIndexes) {
  for await (const att of reader.readAttachments({ name: a.name })) {
    out.attachments.push({ name: att.name, mediaType: att.mediaType, text: new TextDecoder().decode(att.data) });
  }
}
for (const m of reader.metadataIndexes) {
  for await (const md of reader.readMetadata({ name: m.name })) out.metadata.push({ name: md.name, metadata: Object.fromEntries(md.metadata) });
}
const decoders = new Map();
const decoder = (schemaId) => {
  if (!decoders.has(schemaId)) {
    const s = reader.schemasById.get(schemaId);
    if (s.encoding !== "omgidl") throw new Error(`schema ${s.name}: encoding ${s.encoding}`);
    decoders.set(schemaId, new ser.MessageReader(s.name, idl.parseIDL(new TextDecoder().decode(s.data))));
  }
  return decoders.get(schemaId);
};
for await (const m of reader.readMessages()) {
  const channel = reader.channelsById.get(m.channelId);
  const value = decoder(channel.schemaId).readMessage(m.data);
  out.decoded[channel.topic] = (out.decoded[channel.topic] ?? 0) + 1;
  const key = String(m.channelId);
  out.samples[key] ??= [];
  if (out.samples[key].length < dump) out.samples[key].push({ logTime: m.logTime.toString(), publishTime: m.publishTime.toString(), value: plain(value) });
}
if (seek) {
  out.seek = [];
  for await (const m of reader.readMessages({ startTime: seek[0], endTime: seek[1] })) out.seek.push(m.logTime.toString());
}
await handle.close();
process.stdout.write(JSON.stringify(out) + "\n");
