// A Foxglove WebSocket client (@foxglove/ws-protocol, the reference implementation) against
// `teleop view`: checks the negotiated subprotocol and the advertised channels (cdr + ros2msg),
// subscribes to master/state and proxy/state, and decodes each CDR payload with its ros2msg
// schema (@foxglove/rosmsg2-serialization). Prints one JSON line {protocol, channels, decoded,
// seqRising, finite, fixtures} or exits 1.
// Usage: node tools/js/check_foxglove.mjs ws://HOST:PORT [--samples N] [--subprotocol NAME]
import wsProtocol from "@foxglove/ws-protocol";
import WebSocket from "ws";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

const { FoxgloveClient } = wsProtocol;
const url = process.argv[2];
const arg = (name, fallback) => {
  const i = process.argv.indexOf(name);
  return i > 0 ? process.argv[i + 1] : fallback;
};
const wanted = Number(arg("--samples", "50"));
const subprotocol = arg("--subprotocol", FoxgloveClient.SUPPORTED_SUBPROTOCOL);

const ws = new WebSocket(url, [subprotocol]);
const client = new FoxgloveClient({ ws });
const timer = setTimeout(() => fail("timeout: " + JSON.stringify(result)), 20000);
const result = { protocol: null, channels: [], decoded: {}, seqRising: true, finite: true, fixtures: [] };
const subs = new Map();
const lastSeq = new Map();
function fail(message) {
  console.error("check_foxglove: " + message);
  process.exit(1);
}
ws.on("open", () => { result.protocol = ws.protocol; });
client.on("error", (e) => fail(String(e)));
client.on("advertise", (channels) => {
  for (const c of channels) {
    result.channels.push({ topic: c.topic, encoding: c.encoding, schemaName: c.schemaName, schemaEncoding: c.schemaEncoding });
    if (c.encoding !== "cdr") continue;
    if (!c.topic.endsWith("/master/state") && !c.topic.endsWith("/proxy/state")) continue;
    const reader = new MessageReader(parse(c.schema, { ros2: true }));
    subs.set(client.subscribe(c.id), { topic: c.topic, reader });
  }
});
client.on("message", ({ subscriptionId, data }) => {
  const sub = subs.get(subscriptionId);
  if (!sub) return;
  const msg = sub.reader.readMessage(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
  const key = sub.topic.endsWith("/master/state") ? "master" : "proxy";
  result.decoded[key] = (result.decoded[key] ?? 0) + 1;
  const seq = BigInt(msg.seq);
  if (lastSeq.has(key) && seq <= lastSeq.get(key)) result.seqRising = false;
  lastSeq.set(key, seq);
  for (const v of msg.position) if (!Number.isFinite(v)) result.finite = false;
  if (key === "proxy" && !result.fixtures.includes(msg.fixture)) result.fixtures.push(msg.fixture);
  if ((result.decoded.master ?? 0) >= wanted && (result.decoded.proxy ?? 0) >= wanted) {
    clearTimeout(timer);
    console.log(JSON.stringify(result));
    client.close();
    process.exit(0);
  }
});
