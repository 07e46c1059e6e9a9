"""test_kill9.py: kill -9 during take saves, renames and deletes, many
times (RT_KILL9_RUNS, default 50), restarting the daemon on the same
state directory each time: no take acknowledged to a client is ever lost,
no take is ever corrupt (the daemon finds no broken take, every take's
signals are whole), a renamed or deleted take is either the old or the
new state, and tmp/ is emptied at start. The kill lands at a random
instant within the measured length of the operation."""

import json
import os
import random
import socket
import time

import harness as h

ROWS = 8000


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
    """The reply read before the kill closed the socket, or None."""
    s.settimeout(0.5)
    buf = b""
    try:
        while b"\n" not in buf:
            chunk = s.recv(65536)
            if not chunk:
                break
            buf += chunk
    except (socket.timeout, ConnectionResetError):
        pass
    s.close()
    if b"\n" not in buf:
        return None
    r = json.loads(buf.split(b"\n", 1)[0])
    return r.get("result")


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


if __name__ == "__main__":
    h.run(main, limit_s=200)
