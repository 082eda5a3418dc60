#!/usr/bin/python3
"""Generates the CAN golden test data once (committed; the C++ tests read it).

odometry.log       candump -l log: random payloads for every message of
                   odometry.dbc (python-can's writer), plus hand-written RTR,
                   FD, unknown-id and corrupt lines.
odometry_expected.csv  line,id,signal,value: every non-multiplexed signal as
                   decoded by canmatrix, the independent oracle.

Run with Debian's interpreter (python3-can, python3-canmatrix):
  /usr/bin/python3 tests/data/can/make_golden.py
"""
import os
import random

import can
import canmatrix.formats

HERE = os.path.dirname(os.path.abspath(__file__))
random.seed(20260101)

db = canmatrix.formats.loadp_flat(os.path.join(HERE, "odometry.dbc"))
log_path = os.path.join(HERE, "odometry.log")
if os.path.exists(log_path):
    os.remove(log_path)

messages = []
t = 1316000000.0
for _ in range(12):
    for frame in db.frames:
        size = frame.size
        data = bytes(random.getrandbits(8) for _ in range(size))
        t += 0.001
        messages.append(can.Message(timestamp=round(t, 6), arbitration_id=frame.arbitration_id.id,
                                    is_extended_id=frame.arbitration_id.extended,
                                    is_fd=size > 8, data=data, channel="can0"))

writer = can.CanutilsLogWriter(log_path, channel="can0")
for m in messages:
    writer.on_message_received(m)
writer.stop()

with open(log_path) as f:
    lines = f.read().splitlines()
# Bad and special lines the parser must cope with.
extra = [
    "(1316000001.000000) can0 7FF#0102",            # unknown id
    "(1316000001.000100) can0 1B0#R",                # RTR of a mapped message
    "(1316000001.000200) can0 1A0#0E10ZZ",           # corrupt hex
    "(1316000001.000300) can0",                      # truncated
    "(not-a-time) can0 1A0#00",                      # bad timestamp
    "(1316000001.000400) can0 1B0#00112233445566778899",  # 10 bytes on classic CAN
]
lines[5:5] = extra
with open(log_path, "w") as f:
    f.write("\n".join(lines) + "\n")

rows = []
for no, line in enumerate(lines, start=1):
    try:
        parts = line.split()
        ts, _, frame_text = parts[0], parts[1], parts[2]
        ident, _, data_text = frame_text.partition("#")
        fd = data_text.startswith("#")
        if fd:
            data_text = data_text[2:]
        if data_text.startswith("R"):
            continue
        data = bytes.fromhex(data_text)
        float(ts.strip("()"))
    except (ValueError, IndexError):
        continue
    fid = int(ident, 16)
    frame = db.frame_by_id(canmatrix.ArbitrationId(id=fid, extended=len(ident) == 8))
    if frame is None or len(data) != frame.size:
        continue
    decoded = frame.decode(data)
    for sig in frame.signals:
        if sig.multiplex is not None:
            continue
        rows.append(f"{no},{ident},{sig.name},{float(decoded[sig.name].phys_value)!r}")

with open(os.path.join(HERE, "odometry_expected.csv"), "w") as f:
    f.write("line,id,signal,value\n")
    f.write("\n".join(rows) + "\n")
print(len(lines), "log lines,", len(rows), "expected values")
