// A client of swarm-view built on @foxglove/ws-protocol, the protocol's reference client: it subscribes to
// every advertised channel, validates every message against its channel's advertised JSON schema (ajv), and
// writes what it saw to a JSON file for the C++ test (tests/view/test_view.cpp) to check against the mission's
// ground_truth.csv.
//   node protocol_check.mjs ws://127.0.0.1:PORT RESULT.json TIMEOUT_S
// It prints "subscribed N" once it has subscribed to all N channels, and ends when the mission has ended (the
// /summary channel says so) or after TIMEOUT_S. Exit status: 0 with a result file, 1 when it never connected.
import fs from "node:fs";
import ws_protocol from "@foxglove/ws-protocol";
import WebSocket from "ws";
import Ajv from "ajv";

const { FoxgloveClient } = ws_protocol;
const [url, resultFile, timeoutArg] = process.argv.slice(2);
const timeoutMs = 1000 * Number(timeoutArg || 120);

const ajv = new Ajv({ allErrors: false, strict: true });
const result = { server: null, channels: [], counts: {}, invalid: [], transforms: [], times: 0, phases: [], statuses: [] };
const byChannel = new Map(); // channel id -> { topic, validate }
const bySubscription = new Map(); // subscription id -> channel entry
let done = false;

function finish(code) {
  if (done) return;
  done = true;
  fs.writeFileSync(resultFile, JSON.stringify(result));
  process.exit(code);
}

const socket = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws: socket });
client.on("error", (e) => {
  result.invalid.push({ topic: "(connection)", errors: String(e) });
});
client.on("close", () => finish(result.server ? 0 : 1));
client.on("serverInfo", (info) => {
  result.server = info;
});
client.on("status", (s) => result.statuses.push(s));
client.on("time", () => {
  result.times++;
});
client.on("advertise", (channels) => {
  for (const c of channels) {
    let validate = null;
    try {
      if (c.encoding !== "json" || c.schemaEncoding !== "jsonschema") throw new Error(`encoding ${c.encoding}/${c.schemaEncoding}`);
      validate = ajv.compile(JSON.parse(c.schema));
    } catch (e) {
      result.invalid.push({ topic: c.topic, errors: `schema does not compile: ${e.message}` });
      continue;
    }
    byChannel.set(c.id, { topic: c.topic, validate });
    result.channels.push({ topic: c.topic, schemaName: c.schemaName });
    result.counts[c.topic] = 0;
    bySubscription.set(client.subscribe(c.id), byChannel.get(c.id));
  }
  console.log(`subscribed ${bySubscription.size}`);
});
const decoder = new TextDecoder();
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const channel = bySubscription.get(subscriptionId);
  if (!channel) {
    result.invalid.push({ topic: "(unknown subscription)", errors: String(subscriptionId) });
    return;
  }
  result.counts[channel.topic]++;
  let msg;
  try {
    msg = JSON.parse(decoder.decode(data));
  } catch (e) {
    result.invalid.push({ topic: channel.topic, errors: `not JSON: ${e.message}` });
    return;
  }
  if (!channel.validate(msg) && result.invalid.length < 50) {
    result.invalid.push({ topic: channel.topic, errors: ajv.errorsText(channel.validate.errors), sample: JSON.stringify(msg).slice(0, 400) });
  }
  if (channel.topic === "/tf") {
    for (const t of msg.transforms) {
      const id = Number(/^agent_(\d+)$/.exec(t.child_frame_id)?.[1]);
      result.transforms.push({ id, t: t.timestamp.sec + t.timestamp.nsec * 1e-9, ns: String(timestamp),
                               x: t.translation.x, y: t.translation.y, z: t.translation.z });
    }
  } else if (channel.topic === "/summary") {
    if (result.phases[result.phases.length - 1] !== msg.phase) result.phases.push(msg.phase);
    if (msg.phase === "ended") setTimeout(() => finish(0), 1000);
  }
});
setTimeout(() => finish(result.server ? 0 : 1), timeoutMs);
