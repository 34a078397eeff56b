// A Foxglove client of the live view, with the protocol's own client library
// (@foxglove/ws-protocol over the ws package), against a real run:
//   - subscribes to every channel the server advertises and decodes every message: the loop's
//     topics with Foxglove's OMG IDL deserializer from the schema each channel carries, the 3D
//     channels as JSON checked against @foxglove/schemas' JSON Schemas;
//   - over SECONDS: per channel the count, the periods seen (in order, none twice) and each
//     message's log time against its plant time; the server's time messages; the 3D pose
//     against the sensors sample of the same plant time;
//   - every message path of the layout (LAYOUT) is a field of a message seen;
//   - unsubscribing from aero/sensors stops it (others go on);
//   - PUBLISH "refused": the server offers no clientPublish and refuses a publish, with a
//     status; PUBLISH <id>: a select of no such controller is refused by the plant (its answer
//     and its event as error statuses), a select of <id> on aero/select is answered (the
//     plant's answer as a status) and the plant's aero/status then says <id> is in charge.
// usage: node foxglove_client.mjs URL PERIOD_S SECONDS LAYOUT PUBLISH
// Prints one JSON line of what it measured; exits 1 on the first check that fails.
import wsProtocol from "@foxglove/ws-protocol";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import schemas from "@foxglove/schemas/jsonschema.js";
import { readFileSync } from "node:fs";
import WebSocket from "ws";
const { FoxgloveClient } = wsProtocol;

const [url, periodArg, secondsArg, layoutPath, publish] = process.argv.slice(2);
const periodNs = BigInt(Math.round(Number(periodArg) * 1e9));
const seconds = Number(secondsArg);
const fail = (what) => { console.error(`FAIL: ${what}`); process.exit(1); };
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const until = async (what, test, ms) => {
  for (const end = Date.now() + ms; Date.now() < end; await sleep(50)) if (test()) return;
  fail(`${what} within ${ms} ms`);
};

// A JSON Schema check of what Foxglove's schemas use: type, properties (no others allowed:
// every field we send is one of Foxglove's), required, items, minimum, maximum, enum.
function check(schema, value, path) {
  const types = [].concat(schema.type ?? []);
  const typeOf = (v) => Array.isArray(v) ? "array" : v === null ? "null" : Number.isInteger(v) ? "integer" : typeof v;
  if (types.length > 0 && !types.some((t) => t === typeOf(value) || (t === "number" && typeOf(value) === "integer"))) {
    return `${path}: ${typeOf(value)}, the schema says ${types.join("|")}`;
  }
  if (schema.enum && !schema.enum.includes(value)) return `${path}: ${value} not in ${schema.enum}`;
  if (schema.minimum !== undefined && value < schema.minimum) return `${path}: ${value} < ${schema.minimum}`;
  if (schema.maximum !== undefined && value > schema.maximum) return `${path}: ${value} > ${schema.maximum}`;
  if (typeOf(value) === "object" && schema.properties) {
    for (const key of schema.required ?? []) if (!(key in value)) return `${path}.${key}: missing`;
    for (const [key, v] of Object.entries(value)) {
      if (!(key in schema.properties)) return `${path}.${key}: not a field of ${schema.title}`;
      const why = check(schema.properties[key], v, `${path}.${key}`);
      if (why) return why;
    }
  }
  if (typeOf(value) === "array" && schema.items) {
    for (let i = 0; i < value.length; i++) {
      const why = check(schema.items, value[i], `${path}[${i}]`);
      if (why) return why;
    }
  }
  return null;
}
const foxgloveSchemas = { "foxglove.FrameTransforms": schemas.FrameTransforms, "foxglove.SceneUpdate": schemas.SceneUpdate };

const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
let serverInfo = null;
const channels = new Map();  // id → {channel, decode, stats}
const bySub = new Map();
const statuses = [];
const times = { count: 0, last: -1n, backwards: 0 };
let counting = false;
const sensorsPitchAt = new Map();  // log time → [pitch, yaw]
const rig = { transforms: 0, checked: 0, max_pitch_err: 0, max_yaw_err: 0, scenes: 0 };
let lastStatus = null;
const seen = {};  // topic → last decoded message, for the layout's paths

client.on("error", (e) => fail(`connection: ${e}`));
client.on("serverInfo", (info) => { serverInfo = info; });
client.on("status", (s) => statuses.push(s));
client.on("time", (t) => {
  times.count++;
  if (t.timestamp < times.last) times.backwards++;
  times.last = t.timestamp;
});
client.on("advertise", (list) => {
  for (const ch of list) {
    let decode;
    if (ch.encoding === "cdr") {
      if (ch.schemaEncoding !== "omgidl") fail(`${ch.topic}: cdr with schema encoding ${ch.schemaEncoding}`);
      const reader = new MessageReader(ch.schemaName, parseIDL(ch.schema));
      decode = (data) => reader.readMessage(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
    } else if (ch.encoding === "json") {
      if (ch.schemaEncoding !== "jsonschema") fail(`${ch.topic}: json with schema encoding ${ch.schemaEncoding}`);
      JSON.parse(ch.schema);  // Foxglove parses it: it must be JSON
      // Foxglove's well-known schemas are checked against @foxglove/schemas' own; ours
      // (aero.*) against what the channel advertises.
      const schema = foxgloveSchemas[ch.schemaName] ??
        (ch.schemaName.startsWith("aero.") ? JSON.parse(ch.schema) : fail(`${ch.topic}: ${ch.schemaName} is neither Foxglove's nor ours`));
      decode = (data) => {
        const msg = JSON.parse(new TextDecoder().decode(data));
        const why = check(schema, msg, ch.topic);
        if (why) fail(`${ch.topic} does not decode as ${ch.schemaName}: ${why}`);
        return msg;
      };
    } else {
      fail(`${ch.topic}: encoding ${ch.encoding}`);
    }
    channels.set(ch.id, { channel: ch, decode, stats: { count: 0, total: 0, k_first: null, k_last: null, out_of_order: 0, time_errors: 0 } });
  }
});
client.on("unadvertise", (ids) => { for (const id of ids) channels.delete(id); });
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const entry = bySub.get(subscriptionId);
  if (!entry) return;
  const { channel, decode, stats } = entry;
  const msg = decode(data);
  stats.total++;
  seen[channel.topic] = msg;
  if (channel.topic === "aero/status") lastStatus = msg;
  if (channel.topic === "aero/sensors") sensorsPitchAt.set(timestamp, [msg.pitch_rad, msg.yaw_rad]);
  if (channel.topic === "aero/rig/scene") rig.scenes++;
  if (channel.topic === "aero/rig/transforms") {
    rig.transforms++;
    const body = msg.transforms.find((t) => t.child_frame_id === "aero/body");
    const yaw = msg.transforms.find((t) => t.child_frame_id === "aero/yaw");
    const measured = sensorsPitchAt.get(timestamp);
    if (body && yaw && measured) {
      const pitch = -2 * Math.atan2(body.rotation.y, body.rotation.w);
      const yawAngle = 2 * Math.atan2(yaw.rotation.z, yaw.rotation.w);
      const wrap = (a) => Math.abs(Math.atan2(Math.sin(a), Math.cos(a)));
      rig.max_pitch_err = Math.max(rig.max_pitch_err, wrap(pitch - measured[0]));
      rig.max_yaw_err = Math.max(rig.max_yaw_err, wrap(yawAngle - measured[1]));
      rig.checked++;
    }
  }
  if (!counting || channel.encoding !== "cdr") return;
  // The period of the sample, and its plant time: t_ns, or k × period for commands and status.
  const k = channel.topic === "aero/setpoint" ? BigInt(msg.index) : BigInt(msg.k);
  const plant = "t_ns" in msg ? BigInt(msg.t_ns) : "t_from_ns" in msg ? BigInt(msg.t_from_ns) : k * periodNs;
  if (plant >= 0n && timestamp !== plant) stats.time_errors++;
  if (channel.topic.startsWith("aero/command/") && `aero/command/${msg.controller_id}` !== channel.topic) fail(`${channel.topic} carries ${msg.controller_id}'s command`);
  // Status repeats its k (heartbeats and events of one period): in order, not necessarily new.
  if (stats.k_last !== null && (channel.topic === "aero/status" ? k < stats.k_last : k <= stats.k_last)) stats.out_of_order++;
  stats.k_first ??= k;
  stats.k_last = k;
  stats.count++;
});

await new Promise((resolve, reject) => { ws.on("open", resolve); ws.on("error", reject); });
await until("serverInfo and the loop's channels", () => serverInfo && [...channels.values()].some((c) => c.channel.topic.startsWith("aero/command/")), 30000);
if (ws.protocol !== FoxgloveClient.SUPPORTED_SUBPROTOCOL) fail(`subprotocol ${ws.protocol}`);
if (!serverInfo.capabilities.includes("time")) fail("no time capability");
for (const [id, entry] of channels) bySub.set(client.subscribe(id), entry);
const subOf = (topic) => [...bySub.entries()].find(([, e]) => e.channel.topic === topic)?.[0];
await until("a first message on every loop channel", () => [...bySub.values()].every((e) => e.stats.total > 0 || e.channel.topic === "aero/setpoint"), 30000);

// The measured window.
counting = true;
const timesBefore = times.count;
await sleep(seconds * 1000);
counting = false;
const streams = {};
for (const { channel, stats } of bySub.values()) {
  if (channel.encoding !== "cdr" || channel.topic === "aero/setpoint") continue;
  const periods = stats.k_last === null ? 0 : Number(stats.k_last - stats.k_first) + 1;
  streams[channel.topic] = { count: stats.count, periods, k_first: Number(stats.k_first), k_last: Number(stats.k_last),
    out_of_order: stats.out_of_order, time_errors: stats.time_errors };
  if (stats.count === 0) fail(`${channel.topic}: no message in ${seconds} s`);
  if (stats.out_of_order > 0) fail(`${channel.topic}: ${stats.out_of_order} messages out of period order`);
  if (stats.time_errors > 0) fail(`${channel.topic}: ${stats.time_errors} messages not at their plant time`);
  // Each period's sample once (status: at least once a plant second, events besides).
  if (channel.topic !== "aero/status" && stats.count > periods) fail(`${channel.topic}: ${stats.count} messages for ${periods} periods`);
  if (channel.topic !== "aero/status" && stats.count < 0.95 * periods) fail(`${channel.topic}: ${stats.count} of ${periods} periods (< 95 %)`);
}
if (times.count - timesBefore === 0 || times.backwards > 0) fail(`server time: ${times.count - timesBefore} messages, ${times.backwards} going back`);
// The server's time is the plant's: within a plant second of the newest sensors sample.
const newestSensors = [...sensorsPitchAt.keys()].reduce((a, b) => (b > a ? b : a), 0n);
const timeLag = Number(newestSensors - times.last) / 1e9;
if (Math.abs(timeLag) > 1) fail(`server time ${times.last} ns, newest sensors at ${newestSensors} ns`);
if (rig.checked < 10 || rig.max_pitch_err > 1e-9 || rig.max_yaw_err > 1e-9) fail(`3D pose against the sensors: ${JSON.stringify(rig)}`);
if (rig.scenes === 0) fail("no scene on aero/rig/scene");
for (const topic of ["aero/rig/transforms", "aero/rig/scene", "aero/rig/angles"]) {
  const c = [...channels.values()].find((e) => e.channel.topic === topic);
  if (!c || c.stats.total === 0) fail(`${topic}: no message`);
}
const want3d = { "aero/rig/transforms": "foxglove.FrameTransforms", "aero/rig/scene": "foxglove.SceneUpdate" };
for (const [topic, name] of Object.entries(want3d)) {
  if ([...channels.values()].find((e) => e.channel.topic === topic)?.channel.schemaName !== name) fail(`${topic} is not ${name}`);
}

// The layout's message paths name fields of the messages seen.
const layout = JSON.parse(readFileSync(layoutPath, "utf8"));
const paths = new Set();
JSON.stringify(layout, (key, value) => {
  if (typeof value === "string") for (const m of value.matchAll(/(aero\/[A-Za-z0-9_\/]+)\.([A-Za-z0-9_.]+)/g)) paths.add(m[0]);
  return value;
});
let pathsChecked = 0;
for (const p of paths) {
  const [, topic, fields] = p.match(/^(aero\/[A-Za-z0-9_\/]+)\.([A-Za-z0-9_.]+)$/);
  if (!(topic in seen)) {
    if (topic.startsWith("aero/command/")) continue;  // a controller this run does not have
    fail(`the layout's ${p}: no message on ${topic}`);
  }
  let v = seen[topic];
  for (const f of fields.split(".")) {
    if (v === null || typeof v !== "object" || !(f in v)) fail(`the layout's ${p}: no field ${f}`);
    v = v[f];
  }
  pathsChecked++;
}
if (pathsChecked === 0) fail("the layout names no message path of this run");

// Unsubscribe: what was on its way arrives within a second, then nothing more.
const sensorsSub = subOf("aero/sensors");
const sensors = bySub.get(sensorsSub).stats;
const state = bySub.get(subOf("aero/state")).stats;
client.unsubscribe(sensorsSub);
await sleep(1000);
const sensorsAfter = sensors.total, stateAfter = state.total;
await sleep(2000);
const unsubscribe = { sensors_after: sensors.total - sensorsAfter, state_after: state.total - stateAfter };
if (unsubscribe.sensors_after !== 0) fail(`aero/sensors went on after unsubscribe: ${unsubscribe.sensors_after} messages`);
if (unsubscribe.state_after === 0) fail("aero/state stopped too: the unsubscribe was not of one channel");

// Publish: refused without --operator; with it, a select answered by the plant: first one the
// plant refuses (no such controller: its refusal comes back, and as an event), then a real one.
const selectChannel = client.advertise({ topic: "aero/select", encoding: "json", schemaName: "aero.Select" });
const select = async (order) => {
  const before = statuses.length;
  client.sendMessage(selectChannel, new TextEncoder().encode(JSON.stringify({ order: [order] })));
  const found = () => statuses.slice(before).find((s) => s.id === "aero/publish");
  await until(`an answer to the publish of ${order}`, found, 40000);
  return found();
};
const result = {};
if (publish !== "refused") {
  const eventsBefore = statuses.length;
  const refused = await select("nosuch");
  if (refused.level !== 2 || !refused.message.startsWith("select nosuch:")) fail(`a select of no such controller: ${JSON.stringify(refused)}`);
  await until("the plant's refusal as an error status", () => statuses.slice(eventsBefore).some((s) => s.id === undefined && s.level === 2 && /select refused/.test(s.message)), 10000);
  result.refused = refused.message;
}
const order = publish === "refused" ? "cascade" : publish;
const got = await select(order);
const answer = () => got;
result.answer = got.message;
result.level = got.level;
if (publish === "refused") {
  if (serverInfo.capabilities.includes("clientPublish")) fail("a read-only server offers clientPublish");
  if (answer().level !== 2 || !/refused/.test(answer().message)) fail(`the publish was not refused: ${JSON.stringify(answer())}`);
} else {
  if (!serverInfo.capabilities.includes("clientPublish") || !serverInfo.supportedEncodings?.includes("json")) fail(`no clientPublish: ${JSON.stringify(serverInfo)}`);
  if (answer().level !== 0 || !answer().message.startsWith(`select ${order}:`)) fail(`the select was not applied: ${JSON.stringify(answer())}`);
  await until(`aero/status saying ${order} is in charge`, () => lastStatus?.active === order, 30000);
  result.in_charge = lastStatus.active;
}
const events = statuses.filter((s) => s.id === undefined).map((s) => s.message);
console.log(JSON.stringify({ server: serverInfo.name, capabilities: serverInfo.capabilities,
  channels: [...channels.values()].map((c) => `${c.channel.topic} ${c.channel.encoding}/${c.channel.schemaEncoding} ${c.channel.schemaName}`),
  seconds, streams, time_messages: times.count - timesBefore, time_lag_s: timeLag, rig, layout_paths: pathsChecked, unsubscribe,
  publish: result, events: events.slice(0, 8) }));
client.close();
process.exit(0);
