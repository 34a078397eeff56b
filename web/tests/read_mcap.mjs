// Reads an MCAP export back as Foxglove does: @mcap/core's indexed reader (footer, summary,
// chunk indexes, message indexes; chunk CRCs checked), every message decoded with Foxglove's
// OMG IDL deserializer from the schema the file carries. Checks the data-section and summary
// CRCs itself (node:zlib), and prints per channel: count, first and last log time, and the
// decoded fields the test compares with the run's summary.
// usage: node read_mcap.mjs FILE.mcap
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import { readFileSync } from "node:fs";
import { crc32 } from "node:zlib";

const bytes = readFileSync(process.argv[2]);
const fail = (what) => { console.error(`FAIL: ${what}`); process.exit(1); };

// The streaming reader walks every record from the start and checks each CRC it meets.
const stream = new McapStreamReader({ validateCrcs: true });
stream.append(bytes);
let records = 0, dataEndCrc = null, footer = null;
for (let r; (r = stream.nextRecord()); records++) {
  if (r.type === "DataEnd") dataEndCrc = r.dataSectionCrc;
  if (r.type === "Footer") footer = r;
}
if (!stream.done() || footer === null || dataEndCrc === null) fail("the stream reader did not reach the footer");
// Our own check of the two file-level CRCs, from the spec's definitions: DataEnd (13 bytes)
// ends the data section right before the summary.
const dataEndAt = Number(footer.summaryStart) - 13;
if (bytes[dataEndAt] !== 0x0f) fail("no DataEnd record just before the summary");
if (crc32(bytes.subarray(0, dataEndAt)) !== dataEndCrc) fail("the data section's CRC does not match");
const footerAt = bytes.length - 8 - 29;
const summaryCrc = bytes.readUInt32LE(footerAt + 25);
if (crc32(bytes.subarray(Number(footer.summaryStart), footerAt + 25)) !== summaryCrc) fail("the summary's CRC does not match");

const reader = await McapIndexedReader.Initialize({
  readable: { size: async () => BigInt(bytes.length),
    read: async (at, length) => bytes.subarray(Number(at), Number(at + length)) },
});
const decoders = new Map();
for (const [id, ch] of reader.channelsById) {
  const schema = reader.schemasById.get(ch.schemaId);
  if (schema.encoding !== "omgidl" || ch.messageEncoding !== "cdr") fail(`${ch.topic}: ${schema.encoding}/${ch.messageEncoding}`);
  const text = new TextDecoder().decode(schema.data);
  decoders.set(id, new MessageReader(schema.name, parseIDL(text)));
}
const channels = {};
for await (const m of reader.readMessages()) {
  const ch = reader.channelsById.get(m.channelId);
  const msg = decoders.get(m.channelId).readMessage(m.data);
  const c = (channels[ch.topic] ??= { count: 0, first_ns: null, last_ns: null, schema: reader.schemasById.get(ch.schemaId).name });
  c.count++;
  c.first_ns ??= Number(m.logTime);
  c.last_ns = Number(m.logTime);
  if (ch.topic === "aero/sensors") {
    if (Number(msg.k) !== c.count - 1) fail(`sensors out of order: k ${msg.k} as message ${c.count}`);
    if (!Number.isFinite(msg.pitch_rad) || Math.abs(msg.pitch_rad) > 1.1) fail(`sensors k ${msg.k}: pitch ${msg.pitch_rad}`);
    if (BigInt(msg.t_ns) !== m.logTime) fail(`sensors k ${msg.k}: t_ns ${msg.t_ns} but log time ${m.logTime}`);
    c.max_abs_true_pitch_rad = Math.max(c.max_abs_true_pitch_rad ?? 0, Math.abs(msg.true_pitch_rad));
  }
  if (ch.topic.startsWith("aero/command/")) {
    if (`aero/command/${msg.controller_id}` !== ch.topic) fail(`${ch.topic} carries ${msg.controller_id}'s command`);
    c.last_v0_v = msg.v0_v;
  }
  if (ch.topic === "aero/applied") c.last_from = msg.controller_id;
}
const stats = reader.statistics;
let total = 0;
for (const c of Object.values(channels)) total += c.count;
if (BigInt(total) !== stats.messageCount) fail(`read ${total} messages, the statistics say ${stats.messageCount}`);
console.log(JSON.stringify({ records, chunks: reader.chunkIndexes.length, messages: total, channels }));
