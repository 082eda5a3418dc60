// A Foxglove viewer for the integration test of edgecarve-foxglove
// (tests/integration/foxglove_test.cc), built on Foxglove's own client
// library (@foxglove/ws-protocol's FoxgloveClient) and on the schema
// definitions of @foxglove/schemas, so that nothing here comes from the
// server under test: it connects, reads the advertised channels, subscribes
// to all of them, decodes every message with protobufjs from Foxglove's
// definitions (and checks that the server's advertised descriptors decode the
// same), and rebuilds the mesh from the SceneUpdate messages.
//
// Usage: node viewer.js URL OUT_DIR [COUNT]
// COUNT viewers (default 1) connect at once. When OUT_DIR/expect.json appears
// ({"triangles": N}) the program finishes as soon as every viewer's rebuilt
// mesh has N triangles (or after 30 s more) and writes OUT_DIR/triangles.txt
// (viewer 0's mesh, one triangle per line, nine coordinates) and
// OUT_DIR/summary.json (viewer 0 in detail, then every viewer's counts); it
// exits 0 after writing them, 1 if a viewer saw a protocol error.
"use strict";
const fs = require("fs");
const path = require("path");
const WebSocket = require("ws");
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const { foxgloveMessageSchemas, foxgloveEnumSchemas, generateProto } = require("@foxglove/schemas/internal");
const protobuf = require("protobufjs");
const descriptor = require("protobufjs/ext/descriptor");

const [url, outDir, countArg] = process.argv.slice(2);
const viewerCount = Number(countArg || 1);
if (!url || !outDir) {
  console.error("usage: node viewer.js URL OUT_DIR");
  process.exit(2);
}

// Foxglove's definitions as one proto3 file (imports resolved by hand).
function officialRoot() {
  const root = new protobuf.Root();
  for (const file of ["google/protobuf/timestamp.proto", "google/protobuf/duration.proto"]) {
    root.addJSON(protobuf.common.get(file).nested);
  }
  let text = 'syntax = "proto3";\npackage foxglove;\n';
  for (const schema of Object.values(foxgloveMessageSchemas)) {
    const enums = Object.values(foxgloveEnumSchemas).filter((e) => e.parentSchemaName === schema.name);
    text += generateProto(schema, enums)
      .split("\n")
      .filter((line) => !/^\s*(syntax|package|import)\b/.test(line))
      .join("\n");
  }
  protobuf.parse(text, root, { keepCase: true });
  root.resolveAll();
  return root;
}

const official = officialRoot();
const toObject = { longs: String, enums: Number, bytes: String, defaults: false, arrays: true };

function rebuild(primitive) {
  const points = primitive.points || [];
  const indices =
    primitive.indices && primitive.indices.length > 0 ? primitive.indices : points.map((_, i) => i);
  const triangles = [];
  for (let i = 0; i + 2 < indices.length; i += 3) {
    const t = [];
    for (let k = 0; k < 3; ++k) {
      const p = points[indices[i + k]];
      t.push(p.x || 0, p.y || 0, p.z || 0);
    }
    triangles.push(t);
  }
  return triangles;
}

// One viewer: its connection, subscriptions and rebuilt map.
function makeViewer() {
  const v = {
    channels: new Map(), // id -> channel
    subscriptions: new Map(), // subscription id -> channel
    counts: {}, // topic -> messages
    frozen: new Map(), // entity id -> triangles
    receivedIds: {}, // entity id -> times received
    live: [],
    deleteAll: 0,
    maxVersion: 0,
    versionsIncrease: true,
    transforms: 0,
    lastTransform: null,
    poses: 0,
    statuses: [],
    stats: null,
    logs: [],
    advertisedChecked: {},
    images: 0,
    imageFormat: null,
    imageIsJpeg: false,
    imageFrame: null,
    errors: [],
    closed: false,
  };
  v.trianglesNow = () => {
    let n = v.live.length;
    for (const t of v.frozen.values()) n += t.length;
    return n;
  };
  const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  const client = new FoxgloveClient({ ws });
  client.on("error", (e) => v.errors.push(String(e && e.message ? e.message : e)));
  client.on("close", () => {
    v.closed = true;
  });
  client.on("advertise", (list) => {
    for (const channel of list) {
      v.channels.set(channel.id, channel);
      v.subscriptions.set(client.subscribe(channel.id), channel);
    }
  });
  client.on("message", ({ subscriptionId, data }) => {
    const channel = v.subscriptions.get(subscriptionId);
    if (!channel) {
      v.errors.push("message for unknown subscription " + subscriptionId);
      return;
    }
    v.counts[channel.topic] = (v.counts[channel.topic] || 0) + 1;
    const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    if (channel.encoding === "json") {
      const object = JSON.parse(Buffer.from(bytes).toString("utf8"));
      if (channel.topic === "/edgecarve/status") v.statuses.push(object.state);
      if (channel.topic === "/edgecarve/stats") v.stats = object;
      return;
    }
    const type = official.lookupType(channel.schemaName);
    const message = type.toObject(type.decode(bytes), toObject);
    if (!(channel.topic in v.advertisedChecked)) {
      // The server's own descriptor must decode the bytes to the same message.
      const set = descriptor.FileDescriptorSet.decode(Buffer.from(channel.schema, "base64"));
      const theirs = protobuf.Root.fromDescriptor(set).lookupType(channel.schemaName);
      const same =
        JSON.stringify(theirs.toObject(theirs.decode(bytes), toObject)) === JSON.stringify(message);
      v.advertisedChecked[channel.topic] = same;
      if (!same) v.errors.push("advertised schema of " + channel.topic + " decodes differently");
    }
    if (channel.schemaName === "foxglove.SceneUpdate") {
      for (const d of message.deletions || []) {
        if (d.type === 1) {
          v.deleteAll += 1;
          v.frozen.clear();
          v.live = [];
        }
      }
      for (const entity of message.entities || []) {
        v.receivedIds[entity.id] = (v.receivedIds[entity.id] || 0) + 1;
        const version = Number((entity.metadata || []).find((kv) => kv.key === "map_version").value);
        if (version < v.maxVersion) v.versionsIncrease = false;
        v.maxVersion = Math.max(v.maxVersion, version);
        const triangles = [];
        for (const primitive of entity.triangles || []) triangles.push(...rebuild(primitive));
        if (entity.id === "live") v.live = triangles;
        else v.frozen.set(entity.id, triangles);
      }
    } else if (channel.schemaName === "foxglove.FrameTransform") {
      v.transforms += 1;
      v.lastTransform = message;
    } else if (channel.schemaName === "foxglove.PosesInFrame") {
      v.poses = (message.poses || []).length;
    } else if (channel.schemaName === "foxglove.CompressedImage") {
      const jpeg = Buffer.from(message.data || "", "base64");
      v.images += 1;
      v.imageFormat = message.format;
      v.imageIsJpeg = jpeg.length > 4 && jpeg[0] === 0xff && jpeg[1] === 0xd8 && jpeg[2] === 0xff;
      v.imageFrame = message.frame_id;
    } else if (channel.schemaName === "foxglove.Log") {
      v.logs.push(message.message);
    }
  });
  v.summary = () => ({
    topics: [...v.channels.values()].map((c) => c.topic).sort(),
    counts: v.counts,
    frozen_entities: v.frozen.size,
    live_triangles: v.live.length,
    triangles: v.trianglesNow(),
    delete_all: v.deleteAll,
    duplicates: Object.entries(v.receivedIds)
      .filter(([id, n]) => id !== "live" && n > 1)
      .map(([id]) => id),
    max_version: v.maxVersion,
    versions_increase: v.versionsIncrease,
    transforms: v.transforms,
    last_transform: v.lastTransform,
    poses: v.poses,
    statuses: v.statuses,
    stats_has_bridge: v.stats !== null && "bridge" in v.stats,
    bridge: v.stats !== null ? v.stats.bridge : null,
    stats_frames: v.stats !== null ? v.stats.frames : null,
    logs: v.logs,
    images: v.images,
    image_format: v.imageFormat,
    image_is_jpeg: v.imageIsJpeg,
    image_frame: v.imageFrame,
    advertised_checked: v.advertisedChecked,
    closed: v.closed,
    errors: v.errors,
  });
  return v;
}

const viewers = [];
for (let i = 0; i < viewerCount; ++i) viewers.push(makeViewer());

function finish() {
  const lines = [];
  for (const t of viewers[0].frozen.values()) for (const tri of t) lines.push(tri.join(" "));
  for (const tri of viewers[0].live) lines.push(tri.join(" "));
  fs.writeFileSync(path.join(outDir, "triangles.txt"), lines.join("\n") + "\n");
  const all = viewers.map((x) => x.summary());
  const each = all.map((x) => ({
    triangles: x.triangles,
    duplicates: x.duplicates.length,
    delete_all: x.delete_all,
    closed: x.closed,
    errors: x.errors,
  }));
  fs.writeFileSync(path.join(outDir, "summary.json"), JSON.stringify({ ...all[0], viewers: each }, null, 1));
  process.exit(all.every((x) => x.errors.length === 0 && !x.closed) ? 0 : 1);
}

let expected = null;
let deadline = null;
setInterval(() => {
  if (expected === null) {
    const file = path.join(outDir, "expect.json");
    if (fs.existsSync(file)) {
      expected = JSON.parse(fs.readFileSync(file, "utf8"));
      deadline = Date.now() + 30000;
    }
    return;
  }
  if (viewers.every((x) => x.trianglesNow() === expected.triangles) || Date.now() > deadline) finish();
}, 50);
