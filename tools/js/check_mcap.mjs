// Reads an MCAP file with the reference TypeScript library (@mcap/core): McapStreamReader with
// CRC validation over every record, then McapIndexedReader over the summary; prints one JSON
// line {complete, messages, perTopic, schemas, chunks} or exits 1 with the error.
// Usage: node tools/js/check_mcap.mjs FILE [--truncated]  (--truncated: no footer expected)
import { readFileSync } from "node:fs";
import { open } from "node:fs/promises";
import { McapStreamReader, McapIndexedReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";

const path = process.argv[2];
const truncated = process.argv.includes("--truncated");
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
    messages++;
  }
  if (record.type === "DataEnd") dataEnd = true;
  if (record.type === "Footer") footer = true;
}
const result = { complete: reader.done(), footer, dataEnd, messages, perTopic,
                 schemas: [...schemas.values()].map((s) => `${s.name} ${s.encoding}`) };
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
