// Reads an MCAP file with the reference TypeScript library (@mcap/core): McapStreamReader with
// CRC validation over every record, then McapIndexedReader over the summary; prints one JSON
// line {complete, messages, perTopic, schemas, chunks} or exits 1 with the error.
// With --seen CSV (the recorder's --seen-log), every message is also decoded from its ros2msg
// schema by Foxglove's CDR decoder (@foxglove/rosmsg2-serialization) and compared, in file
// order, with the CSV row: topic, source_id, seq (revision for commands), stamp_ns; adds
// {decoded, mismatches, firstMismatch}.
// Usage: node tools/js/check_mcap.mjs FILE [--truncated] [--seen CSV]
//   --truncated: no footer expected (a killed recorder's file)
import { readFileSync } from "node:fs";
import { open } from "node:fs/promises";
import { McapStreamReader, McapIndexedReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

const path = process.argv[2];
const truncated = process.argv.includes("--truncated");
const seenAt = process.argv.indexOf("--seen");
const seen = seenAt > 0
  ? readFileSync(process.argv[seenAt + 1], "utf8").trim().split("\n").slice(1).map((l) => l.split(","))
  : null;
const keys = { "master/state": "master_state", "master/force_command": "force_command",
               "proxy/state": "proxy_state", "slave/state": "slave_state",
               "fixture/command": "fixture_command", trajectory: "trajectory",
               "slave/command": "slave_command" };
const decoders = new Map();
let decoded = 0, mismatches = 0, firstMismatch = null;
const decompressHandlers = await loadDecompressHandlers();
const reader = new McapStreamReader({ validateCrcs: true, decompressHandlers });
reader.append(readFileSync(path));
const channels = new Map();
const schemas = new Map();
const perTopic = {};
let messages = 0, chunks = 0, footer = false, dataEnd = false;
for (let record; (record = reader.nextRecord()); ) {
  if (record.type === "Schema") schemas.set(record.id, record);
  if (record.type === "Channel") channels.set(record.id, record);
  if (record.type === "Message") {
    const topic = channels.get(record.channelId).topic;
    perTopic[topic] = (perTopic[topic] ?? 0) + 1;
    if (seen) {
      const channel = channels.get(record.channelId);
      if (!decoders.has(channel.schemaId)) {
        const text = new TextDecoder().decode(schemas.get(channel.schemaId).data);
        decoders.set(channel.schemaId, new MessageReader(parse(text, { ros2: true })));
      }
      const m = decoders.get(channel.schemaId).readMessage(record.data);
      const key = keys[topic.slice(topic.indexOf("teleop/") + 7)];
      const row = seen[messages] ?? [];
      const got = [key, String(m.source_id ?? 0), String(m.seq ?? m.revision), String(m.stamp_ns)];
      decoded++;
      if (got.join(",") !== row.slice(0, 4).join(",")) {
        mismatches++;
        firstMismatch ??= { index: messages, file: got, seen: row };
      }
    }
    messages++;
  }
  if (record.type === "DataEnd") dataEnd = true;
  if (record.type === "Footer") footer = true;
}
const result = { complete: reader.done(), footer, dataEnd, messages, perTopic,
                 schemas: [...schemas.values()].map((s) => `${s.name} ${s.encoding}`) };
if (seen) Object.assign(result, { decoded, seenRows: seen.length, mismatches, firstMismatch });
if (!truncated) {
  const handle = await open(path, "r");
  const readable = {
    size: async () => BigInt((await handle.stat()).size),
    read: async (offset, length) => {
      const buffer = new Uint8Array(Number(length));
      await handle.read(buffer, 0, Number(length), Number(offset));
      return buffer;
    },
  };
  const indexed = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  result.chunks = indexed.chunkIndexes.length;
  result.statisticsMessages = Number(indexed.statistics?.messageCount ?? -1n);
  let indexedMessages = 0;
  for await (const _ of indexed.readMessages()) indexedMessages++;
  result.indexedMessages = indexedMessages;
  await handle.close();
}
console.log(JSON.stringify(result));
