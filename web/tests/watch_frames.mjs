// Takes the live view's first frames as the page does (ws://HOST/ws, the ws package): the
// hello and the first frame after it, written to DIR/hello.json and DIR/frame.json, for
// aero_json_check to read against their schema (WatchFrame). Exits 1 when they do not come
// within 60 s.
import { writeFileSync } from "node:fs";
import WebSocket from "ws";

const [url, dir] = process.argv.slice(2);
const socket = new WebSocket(url);
const timer = setTimeout(() => {
  console.error("watch_frames: no hello and frame within 60 s");
  process.exit(1);
}, 60000);
socket.on("message", (data) => {
  const text = data.toString();
  const type = JSON.parse(text).type;
  if (type !== "hello" && type !== "frame") return;
  writeFileSync(`${dir}/${type}.json`, text);
  if (type === "frame") {
    clearTimeout(timer);
    socket.close();
    process.exit(0);
  }
});
socket.on("error", (e) => {
  console.error(`watch_frames: ${e.message}`);
  process.exit(1);
});
