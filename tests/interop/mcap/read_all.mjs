// A Foxglove WebSocket client that takes everything, as the Foxglove app
// does with every panel open: it subscribes to every channel the server
// advertises (those advertised later too, as xvert_foxglove_bridge --all does
// for each rig it finds) and decodes every message with the advertised
// schema (@foxglove/omgidl-serialization for cdr, JSON.parse for json).
//
//   node read_all.mjs ws://127.0.0.1:PORT OUT
//
// Writes OUT/ready once subscribed to the first advertise, and stops when
// OUT/done appears. Prints one JSON line: per topic the messages received and
// decode errors, and for each LoopStats topic the last `steps` decoded.
// Used by scripts/observer_cost.sh (the bridge's cost with a client taking
// everything) and tests/integration/lab_three_rigs.sh (a lab's bridge).
import fs from "node:fs";
import path from "node:path";
import WebSocket from "ws";
import wsProtocol from "@foxglove/ws-protocol";  // CommonJS: no named exports
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";

const { FoxgloveClient } = wsProtocol;
const [url, out] = process.argv.slice(2);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

const client = new FoxgloveClient({ ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
const bySub = new Map();  // subscription id -> { topic, decode }
const topics = {};        // topic -> { messages, decode_errors, last_steps }
client.on("error", (e) => {
  console.error(`read_all: ${e.message ?? e}`);
  process.exit(1);
});
client.on("advertise", (channels) => {
  for (const c of channels) {
    const reader = c.encoding === "cdr" ? new MessageReader(c.schemaName, parseIDL(c.schema)) : null;
    const decode = reader ? (b) => reader.readMessage(b) : (b) => JSON.parse(new TextDecoder().decode(b));
    topics[c.topic] = { messages: 0, decode_errors: 0, last_steps: null };
    bySub.set(client.subscribe(c.id), { topic: c.topic, decode, stats: c.schemaName === "xvert::msg::LoopStats" });
  }
  if (!fs.existsSync(path.join(out, "ready"))) fs.writeFileSync(path.join(out, "ready"), "");
});
client.on("message", ({ subscriptionId, data }) => {
  const s = bySub.get(subscriptionId);
  if (!s) return;
  const t = topics[s.topic];
  ++t.messages;
  try {
    const v = s.decode(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
    if (s.stats) t.last_steps = Number(v.steps);
  } catch (e) {
    ++t.decode_errors;
  }
});
while (!fs.existsSync(path.join(out, "done"))) await sleep(50);
console.log(JSON.stringify({ topics }));
client.close();
process.exit(0);
