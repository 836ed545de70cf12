// A minimal client of the Foxglove WebSocket protocol v1 (the server is webview/src/server.cpp):
// subscribes to the named topics as they are advertised, hands each MessageData frame
// (0x01 | u32 subscription id | u64 time ns | payload) to onMessage, and reconnects after a
// lost connection without a reload.
export function connectFoxglove(url, topics, { onMessage, onState }) {
  let nextId = 1;
  let retryMs = 500;
  function open() {
    const ws = new WebSocket(url, ["foxglove.websocket.v1"]);
    ws.binaryType = "arraybuffer";
    const subscriptions = new Map(); // subscription id -> channel
    ws.onopen = () => {
      retryMs = 500;
      onState("open");
    };
    ws.onmessage = (event) => {
      if (typeof event.data === "string") {
        const msg = JSON.parse(event.data);
        if (msg.op === "advertise") {
          const wanted = msg.channels.filter((c) => topics.includes(c.topic));
          const list = wanted.map((c) => {
            const id = nextId++;
            subscriptions.set(id, c);
            return { id, channelId: c.id };
          });
          if (list.length > 0) ws.send(JSON.stringify({ op: "subscribe", subscriptions: list }));
        } else if (msg.op === "serverInfo") {
          onState("info", msg);
        }
        return;
      }
      const view = new DataView(event.data);
      if (view.byteLength < 13 || view.getUint8(0) !== 1) return;
      const channel = subscriptions.get(view.getUint32(1, true));
      if (channel === undefined) return;
      onMessage(channel, new Uint8Array(event.data, 13), view.getBigUint64(5, true));
    };
    ws.onclose = () => {
      onState("closed");
      setTimeout(open, retryMs);
      retryMs = Math.min(retryMs * 2, 4000);
    };
    ws.onerror = () => ws.close();
  }
  open();
}
