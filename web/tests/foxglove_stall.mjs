// A Foxglove client that subscribes to every channel and then never reads: its socket is
// paused, so the kernel's buffers fill and the server's writes to it stop. Stays until killed.
// With "read" it reads everything instead (tools/aero bench_foxglove's reading client).
// usage: node foxglove_stall.mjs URL [stall|read]
import WebSocket from "ws";

const ws = new WebSocket(process.argv[2], ["foxglove.websocket.v1"]);
const channels = new Map();
let waiting = null;
ws.on("error", (e) => { console.error(`FAIL: ${e}`); process.exit(1); });
ws.on("message", (data, binary) => {
  if (binary) return;
  const msg = JSON.parse(data.toString());
  if (msg.op !== "advertise") return;
  for (const c of msg.channels) channels.set(c.id, c);
  // Once the controllers' channels are there (they come with their first commands).
  if (waiting !== null || ![...channels.values()].some((c) => c.topic.startsWith("aero/command/"))) return;
  waiting = setTimeout(() => {
    const ids = [...channels.keys()];
    ws.send(JSON.stringify({ op: "subscribe", subscriptions: ids.map((id, i) => ({ id: i, channelId: id })) }));
    // From here on nothing is read.
    if (process.argv[3] === "read") return console.log(`reading ${ids.length} channels`);
    setTimeout(() => { ws._socket.pause(); console.log(`stalled, subscribed to ${ids.length} channels`); }, 100);
  }, 500);
});
setInterval(() => {}, 1 << 30);
