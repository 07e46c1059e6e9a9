"""test_kill9.py: kill -9 during take saves, renames and deletes, many
times (RT_KILL9_RUNS, default 50), restarting the daemon on the same
state directory each time: no take acknowledged to a client is ever lost,
no take is ever corrupt (the daemon finds no broken take, every take's
signals are whole), a renamed or deleted take is either the old or the
new state, and tmp/ is emptied at start. The kill lands at a random
instant within the measured length of the operation.

Then the same for the save of live takes that keep their raw frames
(RT_KILL9_FRAMES_RUNS times, default 12, the virtual camera replaying
fixtures/demo/ref.rtv): each run records a second or so with keep_frames
and is killed within twice a measured take.stop (so that some saves are
cut before the rename, some after it but before the reply, and some are
acknowledged). Every take is whole
or absent: an acknowledged take is there with its frames, the count the
reply said; every take listed has a finished frames.rtv whose records
all pass their CRC and whose count is meta.json's; no take directory
holds anything else; tmp/ (where the frames streamed) is emptied."""

import json
import os
import random
import struct
import time
import zlib

import harness as h

ROWS = 8000
REF = os.path.join(h.DEMO, "ref.rtv")


def csv_text(seed):
    rnd = random.Random(seed)
    rows = ["t,s,a,b"]
    for i in range(ROWS):
        rows.append("%.6f,%.9f,%.9f,%.9f" % (i / 60.0, rnd.gauss(0, 1),
                                             rnd.gauss(0, 1), rnd.gauss(0, 1)))
    return "\n".join(rows) + "\n"


def send(d, method, params):
    """Sends one request on a raw socket; returns the socket (the reply,
    if any, is read after the kill)."""
    s = h.raw_socket(d.sock)
    s.sendall(json.dumps({"jsonrpc": "2.0", "id": 1, "method": method,
                            "params": params}).encode() + b"\n")
    return s


def acknowledged(s):
    """The result read before the kill closed the socket, or None."""
    r = h.first_reply(s)
    return r.get("result") if r is not None else None


def verify(d, c, expect):
    """Every acknowledged fact holds; every take is whole."""
    with open(d.log) as f:
        log = f.read()
    h.check("is broken" not in log, "a broken take was found:\n" + log[-2000:])
    takes = {t["id"]: t for t in c.take_list()}
    for tid, want in list(expect.items()):
        if want is None:
            h.check(tid not in takes, "deleted take %s is back" % tid)
            continue
        if want == "maybe":
            # A delete cut by the kill: gone or whole, nothing between.
            if tid not in takes:
                expect[tid] = None
            continue
        h.check(tid in takes, "acknowledged take %s lost" % tid)
        if want != "any":
            h.check(takes[tid]["name"] == want,
                    "take %s is called %r, expected %r" %
                    (tid, takes[tid]["name"], want))
    for tid, t in takes.items():
        h.check(t["n_samples"] == ROWS and t["columns"] == ["s", "a", "b"],
                "take %s is not whole: %r" % (tid, t))
    sig = c.take_get(random.choice(list(takes)), signals=True)["signals"] \
        if takes else None
    h.check(sig is None or len(sig["columns"]["b"]) == ROWS, "signals cut")
    h.check(os.listdir(os.path.join(d.state, "tmp")) == [],
            "tmp/ not emptied at start")
    return takes


def one_run(tmp, k, expect, op_s, rnd):
    d = h.Daemon(tmp, name="retimed")
    d.start()
    c = d.client()
    takes = verify(d, c, expect)
    kind = rnd.choice(["import", "import", "rename", "delete"]) \
        if takes else "import"
    t0 = time.monotonic()
    if kind == "import":
        s = send(d, "take.import", {"name": "run%d" % k, "role": "new",
                                    "csv": csv_text(k)})
    else:
        tid = rnd.choice(list(takes))
        if kind == "rename":
            s = send(d, "take.rename", {"id": tid, "name": "renamed%d" % k})
        else:
            s = send(d, "take.delete", {"id": tid})
    time.sleep(rnd.uniform(0, op_s))
    d.kill9()
    elapsed = time.monotonic() - t0
    r = acknowledged(s)
    if kind == "import" and r:
        expect[r["take"]["id"]] = "run%d" % k
    elif kind == "rename":
        # Old or new name: both are whole states; acknowledged: new.
        expect[tid] = "renamed%d" % k if r else "any"
    elif kind == "delete":
        expect[tid] = None if r else "maybe"
    # Takes whose reply was lost may or may not be there: "any".
    c.close()
    return kind, r is not None, elapsed


def rtv_frames(path):
    """The frame count of a finished .rtv whose every record is whole."""
    with open(path, "rb") as f:
        data = f.read()
    h.check(data[:4] == b"RTV1", "%s: not an .rtv" % path)
    count = struct.unpack_from("<Q", data, 24)[0]
    pos, n = 32, 0
    while pos < len(data):
        size, crc = struct.unpack_from("<II", data, pos + 16)
        body = data[pos + 24:pos + 24 + size]
        h.check(len(body) == size and zlib.crc32(body) == crc,
                "%s: record %d torn or damaged" % (path, n))
        pos += 24 + size
        n += 1
    h.check(count == n and n > 0, "%s: count %d, %d records" % (path, count, n))
    return n


def verify_frames(d, c, expect):
    """Acknowledged takes are there with their frames; every take is
    whole: signals, meta and a finished frames.rtv, nothing else."""
    with open(d.log) as f:
        log = f.read()
    h.check("is broken" not in log and "ignoring the frames" not in log,
            "a broken take was found:\n" + log[-2000:])
    takes = {t["id"]: t for t in c.take_list()}
    for tid, n in expect.items():
        h.check(tid in takes and takes[tid]["n_frames"] == n,
                "acknowledged take %s (%d frames): %r" % (tid, n, takes.get(tid)))
    for tid, t in takes.items():
        tdir = os.path.join(d.state, "takes", tid)
        h.check(t["has_frames"] and sorted(os.listdir(tdir)) ==
                ["frames.rtv", "meta.json", "signals.csv"],
                "take %s: %r, %r" % (tid, t, os.listdir(tdir)))
        h.check(rtv_frames(os.path.join(tdir, "frames.rtv")) == t["n_frames"],
                "take %s: frames.rtv against meta.json" % tid)
    h.check(os.listdir(os.path.join(d.state, "tmp")) == [],
            "tmp/ not emptied at start")
    return takes


def frames_run(base, k, expect, op_s, rnd):
    """One frame-keeping take, its take.stop cut by a kill (op_s None:
    not cut, measured). Returns the measured length or None."""
    d = h.Daemon(base, source=REF, loop=1, name="retimed-frames").start()
    c = d.client()
    verify_frames(d, c, expect)
    d.wait_stream(c)
    c.take_start("new", "frames%d" % k, keep_frames=True)
    time.sleep(1.0 + rnd.uniform(0, 0.5))
    if op_s is None:
        t0 = time.monotonic()
        t = c.take_stop()
        took = time.monotonic() - t0
        expect[t["id"]] = t["n_frames"]
        d.stop()
        return took
    s = send(d, "take.stop", {})
    time.sleep(rnd.uniform(0, op_s))
    d.kill9()
    r = acknowledged(s)
    if r:
        expect[r["take"]["id"]] = r["take"]["n_frames"]
    c.close()
    return None


def kill9_frames(tmp, rnd):
    runs = int(os.environ.get("RT_KILL9_FRAMES_RUNS", "12"))
    base = os.path.join(tmp, "frames")
    os.makedirs(base)
    expect = {}
    op_s = frames_run(base, 0, expect, None, rnd) * 2
    for k in range(1, runs + 1):
        frames_run(base, k, expect, op_s, rnd)
    d = h.Daemon(base, name="retimed-frames-last").start()
    takes = verify_frames(d, d.client(), expect)
    acked = len(expect) - 1
    print("kill -9 during frame-keeping saves: %d runs: %d acknowledged, "
          "%d saved but cut before the reply, %d absent; take.stop ~%.0f ms" %
          (runs, acked, len(takes) - 1 - acked, runs - (len(takes) - 1),
           op_s * 1000 / 2))
    h.check(len(expect) - 1 < runs,
            "no kill landed before the reply: the test tested nothing")
    d.stop()


def main(tmp):
    runs = int(os.environ.get("RT_KILL9_RUNS", "50"))
    rnd = random.Random(1234)
    expect = {}
    # How long an import takes here: the kills land within it.
    d = h.Daemon(tmp, name="retimed").start()
    c = d.client()
    t0 = time.monotonic()
    first = c.take_import("first", "new", csv=csv_text(0))
    op_s = (time.monotonic() - t0) * 1.3
    expect[first["id"]] = "first"
    d.stop()
    acked = {}
    for k in range(1, runs + 1):
        kind, ack, _ = one_run(tmp, k, expect, op_s, rnd)
        acked.setdefault(kind, [0, 0])[0 if ack else 1] += 1
    d = h.Daemon(tmp, name="retimed").start()
    verify(d, d.client(), expect)
    print("kill -9 runs: %d (acknowledged/cut: %r), operation ~%.0f ms" %
          (runs, acked, op_s * 1000 / 1.3))
    h.check(sum(v[1] for v in acked.values()) > 0,
            "no kill landed before the reply: the test tested nothing")
    kill9_frames(tmp, rnd)


if __name__ == "__main__":
    h.run(main, limit_s=320)
