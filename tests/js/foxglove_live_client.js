#!/usr/bin/env node
// A Foxglove WebSocket client built from the protocol's own packages, for the live-view test:
//
//   node foxglove_live_client.js URL OUT.json TOPIC...
//
// Connects to URL (subprotocol foxglove.sdk.v1, via @foxglove/ws-protocol's FoxgloveClient), records the
// server info and every advertised channel, subscribes to each TOPIC once it is advertised, and
// decodes every message it receives with the channel's advertised schema: the `ros2msg` text is
// parsed by @foxglove/rosmsg and the `cdr` payload read by @foxglove/rosmsg2-serialization, the
// decoder Foxglove itself uses. Prints `subscribed N` when every TOPIC is subscribed. When the
// server closes the connection (the run ended) it writes OUT.json:
//   { serverInfo, channels: [{topic, encoding, schemaName, schemaEncoding}], statuses: [...],
//     messages: { TOPIC: [{ logTimeNs, msg }] } }
// with 64-bit integers as numbers (exact below 2^53). Exits 0, or 1 on an error, a channel that
// is not cdr/ros2msg, a message that does not decode, or after FRACSIM_LIVE_CLIENT_TIMEOUT_S
// (default 120) seconds.
"use strict";

const fs = require("fs");
const WebSocket = require("ws");
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");

const [url, outPath, ...topics] = process.argv.slice(2);
if (!url || !outPath || topics.length === 0) {
  console.error("usage: node foxglove_live_client.js URL OUT.json TOPIC...");
  process.exit(2);
}
const timeoutS = Number(process.env.FRACSIM_LIVE_CLIENT_TIMEOUT_S || "120");

const result = { serverInfo: null, channels: [], statuses: [], messages: {} };
for (const t of topics) {
  result.messages[t] = [];
}
const bySubscription = new Map();
let failed = null;

// BigInt (uint64, int64, Time) to a plain number, so the result is JSON.
function plain(value) {
  if (typeof value === "bigint") {
    return Number(value);
  }
  if (Array.isArray(value) || ArrayBuffer.isView(value)) {
    return Array.from(value, plain);
  }
  if (value !== null && typeof value === "object") {
    return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, plain(v)]));
  }
  return value;
}

function finish(code) {
  fs.writeFileSync(outPath, JSON.stringify(result));
  if (failed) {
    console.error(`foxglove_live_client: ${failed}`);
  }
  process.exit(failed ? 1 : code);
}

// The Foxglove SDK's server (0.30) speaks the protocol under the name `foxglove.sdk.v1` only:
// the same messages as `foxglove.websocket.v1` (ws-protocol's SUPPORTED_SUBPROTOCOL), renamed.
// FoxgloveClient leaves the subprotocol to the WebSocket (ws-protocol >= 0.7.5).
const SUBPROTOCOL = "foxglove.sdk.v1";
const client = new FoxgloveClient({ ws: new WebSocket(url, [SUBPROTOCOL]) });

client.on("serverInfo", (info) => {
  result.serverInfo = info;
});
client.on("status", (status) => {
  result.statuses.push(status);
});
client.on("advertise", (channels) => {
  for (const ch of channels) {
    result.channels.push({
      topic: ch.topic,
      encoding: ch.encoding,
      schemaName: ch.schemaName,
      schemaEncoding: ch.schemaEncoding,
    });
    if (!topics.includes(ch.topic)) {
      continue;
    }
    if (ch.encoding !== "cdr" || ch.schemaEncoding !== "ros2msg") {
      failed = `${ch.topic}: encoding ${ch.encoding}, schema encoding ${ch.schemaEncoding} (want cdr, ros2msg)`;
      client.close();
      return;
    }
    const reader = new MessageReader(parse(ch.schema, { ros2: true }));
    bySubscription.set(client.subscribe(ch.id), { topic: ch.topic, reader });
  }
  if (bySubscription.size === topics.length) {
    console.log(`subscribed ${bySubscription.size}`);
  }
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const sub = bySubscription.get(subscriptionId);
  if (!sub) {
    return;
  }
  try {
    const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    result.messages[sub.topic].push({ logTimeNs: Number(timestamp), msg: plain(sub.reader.readMessage(bytes)) });
  } catch (e) {
    failed = `${sub.topic}: message ${result.messages[sub.topic].length} does not decode: ${e}`;
    client.close();
  }
});
client.on("error", (e) => {
  failed = `connection error: ${e && e.message ? e.message : e}`;
});
client.on("close", () => finish(0));

setTimeout(() => {
  failed = `no end of the run after ${timeoutS} s`;
  finish(1);
}, timeoutS * 1000).unref();
