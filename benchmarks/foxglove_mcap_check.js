// Read an MCAP file with Foxglove's own libraries, as Foxglove reads it: the indexed reader
// (@mcap/core) over the summary, every message decoded (ros2msg schemas parsed by
// @foxglove/rosmsg, CDR by @foxglove/rosmsg2-serialization; JSON channels as JSON), the
// counts checked against the summary's statistics, then a full linear pass over every record
// with CRCs validated. Not part of the test suite (it needs Node.js); docs/performance.md,
// "ROS 2 and IR-SIM", has the command:
//
//   npm install --prefix /tmp/mcapcheck @mcap/core@2.2.2 @mcap/nodejs@1.0.2 @mcap/support@1.1.0 \
//       @foxglove/rosmsg@5.0.5 @foxglove/rosmsg2-serialization@3.1.0
//   NODE_PATH=/tmp/mcapcheck/node_modules node benchmarks/foxglove_mcap_check.js FILE.mcap
//
// Prints one JSON line (messages, records, messages per topic); exits 1 with FAIL on a problem.
const fs = require("fs/promises");
const fsSync = require("fs");
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const { FileHandleReadable } = require("@mcap/nodejs");
const { loadDecompressHandlers } = require("@mcap/support");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");

(async () => {
  const path = process.argv[2];
  const decompressHandlers = await loadDecompressHandlers();
  const fh = await fs.open(path, "r");
  const reader = await McapIndexedReader.Initialize({ readable: new FileHandleReadable(fh), decompressHandlers });
  const readers = new Map();
  for (const [id, ch] of reader.channelsById) {
    const sc = reader.schemasById.get(ch.schemaId);
    if (ch.messageEncoding === "cdr") {
      if (sc.encoding !== "ros2msg") throw new Error(`${ch.topic}: schema ${sc.encoding}`);
      readers.set(id, new MessageReader(parse(new TextDecoder().decode(sc.data), { ros2: true })));
    }
  }
  const counts = new Map();
  let first = new Map();
  for await (const m of reader.readMessages()) {
    counts.set(m.channelId, (counts.get(m.channelId) || 0) + 1);
    const r = readers.get(m.channelId);
    const v = r ? r.readMessage(m.data) : JSON.parse(new TextDecoder().decode(m.data));
    if (!first.has(m.channelId)) first.set(m.channelId, v);
  }
  const stats = reader.statistics;
  for (const [id, n] of stats.channelMessageCounts) {
    if (counts.get(id) !== Number(n)) throw new Error(`channel ${id}: ${counts.get(id)} read, ${n} in statistics`);
  }
  // a full linear pass: every record, CRCs checked (McapStreamReader validates them by default)
  const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  stream.append(fsSync.readFileSync(path));
  let records = 0, rec;
  while ((rec = stream.nextRecord())) records++;
  if (!stream.done()) throw new Error("stream reader did not reach the footer");
  const out = {};
  for (const [id, ch] of reader.channelsById) out[ch.topic] = counts.get(id) || 0;
  const scan = [...reader.channelsById].find(([, c]) => c.topic === "/scan");
  const odom = [...reader.channelsById].find(([, c]) => c.topic === "/odom");
  console.log(JSON.stringify({ messages: Number(stats.messageCount), records, topics: out,
    first_odom_x: odom && first.get(odom[0]).pose.pose.position.x,
    first_scan_beams: scan && first.get(scan[0]).ranges.length }));
  await fh.close();
})().catch((e) => { console.error("FAIL", e.message); process.exit(1); });
