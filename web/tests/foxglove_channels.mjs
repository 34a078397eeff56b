// Follows a Foxglove server's channels and status messages, one line each as they come
// (with @foxglove/ws-protocol): "advertise TOPIC ID", "unadvertise TOPIC ID",
// "status LEVEL MESSAGE". Stays until killed.
// usage: node foxglove_channels.mjs URL
import wsProtocol from "@foxglove/ws-protocol";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;
const client = new FoxgloveClient({ ws: new WebSocket(process.argv[2], [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
const topics = new Map();
client.on("error", (e) => { console.error(`FAIL: ${e}`); process.exit(1); });
client.on("advertise", (list) => {
  for (const c of list) { topics.set(c.id, c.topic); console.log(`advertise ${c.topic} ${c.id}`); }
});
client.on("unadvertise", (ids) => {
  for (const id of ids) console.log(`unadvertise ${topics.get(id)} ${id}`);
});
client.on("status", (s) => console.log(`status ${s.level} ${s.message}`));
