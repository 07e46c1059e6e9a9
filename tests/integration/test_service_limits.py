"""test_service_limits.py: the limits that keep the service alive (issue
14 D), each reproduced against the real daemon on its own socket, bounded
in time:
- four 60 MB lines at once while a status loop runs and the test, as the
  service manager, times the WATCHDOG=1 pings: status latency and the
  ping gap stay under 5 s (they were 22 s: the lines were parsed on the
  main loop);
- a partial line (no LF) is cut after partial_line_s with -32007;
- 64 idle connections (max_clients 64): the oldest makes room for a new
  client, served after about 1 s; the others are cut after
  first_request_s;
- max_clients_per_uid: connection 5 of a non-root uid gets -32007 (root
  is exempt);
- a client that queues four long correspondences and disconnects: the
  queued ones are dropped, and another client's small correspond is
  answered after at most the one already running;
- two clients' long jobs interleave on the compute thread (round robin);
- max_correspond_cells: -32007 naming the limit and both sizes;
- max_input_bytes: a line growing past the server's budget is cut;
- SIGTERM with four 60 MB lines queued: the lines not yet being parsed
  are dropped unparsed, and retimed exits 0.
Figures are printed (docs/reliability.md quotes them). Load goes only to
the daemon's socket in the test's temporary directory."""

import json
import math
import os
import re
import socket
import threading
import time

import harness as h
from test_notify import Manager

IDLE_S = 2          # first_request_s and partial_line_s of the tests
HUGE = 60 * 1000 * 1000
WATCHDOG_US = 3000000   # pings every 1 s (a third)


def req(method, params=None, rid=1):
    o = {"jsonrpc": "2.0", "id": rid, "method": method}
    if params is not None:
        o["params"] = params
    return (json.dumps(o) + "\n").encode()


def quantile(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))] if xs else 0.0


def status_loop(d, stop, lat):
    c = d.client(timeout=60)
    while not stop.is_set():
        t0 = time.monotonic()
        c.status()
        lat.append(time.monotonic() - t0)
        if lat[-1] > 0.3 and os.environ.get("RT_DEBUG"):
            print("slow status at %.2f: %.2f s" % (t0, lat[-1]))
        time.sleep(0.02)
    c.close()


def huge_line():
    """A 60 MB line: status with a 30M-value pad (parsing it builds
    ~1.3 GB of jansson)."""
    pad = b"[]," * ((HUGE - 80) // 3)
    return b'{"jsonrpc":"2.0","id":1,"method":"status","params":{"pad":[' + \
        pad + b'1]}}\n'


def hello_socket(path, buf):
    """A raw connection past its hello."""
    s = h.raw_socket(path)
    s.settimeout(120)
    h.rpc(s, {"jsonrpc": "2.0", "id": 0, "method": "hello"}, buf)
    return s


def huge_sender(path, out):
    """One huge line after a hello; out gets (reply, seconds)."""
    buf = [b""]
    s = hello_socket(path, buf)
    line = huge_line()
    t0 = time.monotonic()
    s.sendall(line)
    r = h.read_line(s, buf)
    out.append((json.loads(r) if r else None, time.monotonic() - t0))
    if os.environ.get("RT_DEBUG"):
        print("huge sent at %.2f, reply at %.2f" % (t0, time.monotonic()))
    s.close()


def dog_gaps(m, stop, gaps):
    last = time.monotonic()
    while not stop.is_set():
        for msg in m.read(0.2):
            if msg.get("WATCHDOG") == "1":
                t = time.monotonic()
                gaps.append(t - last)
                last = t
    gaps.append(time.monotonic() - last)


def huge_lines(tmp):
    m = Manager(tmp)
    d = h.Daemon(os.path.join(tmp, "huge"), source=os.path.join(h.DEMO, "ref.rtv"),
                 loop=1, env={"NOTIFY_SOCKET": m.path,
                              "WATCHDOG_USEC": str(WATCHDOG_US)},
                 name="retimed-huge")
    os.makedirs(d.tmp)
    d.start()
    m.wait_for("READY", 20)
    stop, lat, gaps, out = threading.Event(), [], [], []
    loops = [threading.Thread(target=status_loop, args=(d, stop, lat)),
             threading.Thread(target=dog_gaps, args=(m, stop, gaps))]
    for t in loops:
        t.start()
    time.sleep(1.5)
    t0 = time.monotonic()
    senders = [threading.Thread(target=huge_sender, args=(d.sock, out))
               for _ in range(4)]
    for t in senders:
        t.start()
    for t in senders:
        t.join(150)
    wall = time.monotonic() - t0
    time.sleep(1.5)
    stop.set()
    for t in loops:
        t.join(30)
    h.check(len(out) == 4 and all(r and r["error"]["code"] == -32602
                                  for r, _ in out),
            "the huge lines' replies: %r" % [(r and r.get("error"), s)
                                             for r, s in out])
    print("test_service_limits: four 60 MB lines answered in %.1f s; "
          "status %d calls, p50 %.3f s, p99 %.3f s, max %.3f s; "
          "watchdog gap max %.2f s (WatchdogSec %.0f s)" %
          (wall, len(lat), quantile(lat, 0.5), quantile(lat, 0.99),
           max(lat), max(gaps), WATCHDOG_US / 1e6))
    h.check(max(lat) <= 5.0, "status waited %.1f s" % max(lat))
    h.check(max(gaps) <= 5.0, "watchdog gap %.1f s" % max(gaps))
    # The last trees (30M values each) are freed on rt-parse before the
    # exit: ~2 s in the plain build, ~24 s under ASan.
    t0 = time.monotonic()
    h.check(d.stop(timeout=120) == 0, "retimed did not exit 0")
    print("test_service_limits: exit 0 %.1f s after SIGTERM" %
          (time.monotonic() - t0))


def stop_drops_queued_lines(tmp):
    """SIGTERM with four huge lines queued: the one being parsed
    finishes, the others are dropped unparsed, retimed exits 0."""
    d = h.Daemon(os.path.join(tmp, "stopq"), name="retimed-stopq")
    os.makedirs(d.tmp)
    d.start()
    line, socks = huge_line(), []

    def send():
        s = hello_socket(d.sock, [b""])
        s.sendall(line)
        socks.append(s)

    senders = [threading.Thread(target=send) for _ in range(4)]
    for t in senders:
        t.start()
    for t in senders:
        t.join(60)
    time.sleep(1)       # the socket buffers' tails read: all four queued
    t0 = time.monotonic()
    rc = d.stop(timeout=120)
    took = time.monotonic() - t0
    for s in socks:
        s.close()
    with open(d.log) as f:
        m = re.search(r"(\d+) queued request lines? dropped unparsed",
                      f.read())
    h.check(rc == 0, "retimed did not exit 0")
    h.check(len(socks) == 4 and m and int(m.group(1)) >= 1,
            "SIGTERM with four huge lines queued: %s" %
            (m.group(0) if m else "nothing dropped"))
    print("test_service_limits: SIGTERM with four 60 MB lines queued: %s "
          "unparsed, exit 0 after %.1f s" % (m.group(1), took))


def partial_line(d):
    s = h.raw_socket(d.sock)
    buf = [b""]
    h.rpc(s, {"jsonrpc": "2.0", "id": 0, "method": "hello"}, buf)
    t0 = time.monotonic()
    s.sendall(b'{"jsonrpc":"2.0","id":1,"method":"status"')
    r = json.loads(h.read_line(s, buf))
    waited = time.monotonic() - t0
    h.check(r["id"] is None and r["error"]["code"] == -32007 and
            r["error"]["data"]["limit"] == "partial_line_s",
            "partial line: %r" % r)
    h.check(h.read_line(s, buf) == b"", "not closed after partial_line_s")
    h.check(IDLE_S <= waited <= IDLE_S + 2, "cut after %.2f s" % waited)
    print("test_service_limits: a partial line cut after %.2f s "
          "(partial_line_s %d)" % (waited, IDLE_S))


def idle_connections(d):
    """64 idle connections fill max_clients: a new client is served once
    the oldest idle one is 1 s old (it makes room), the others are cut
    after first_request_s."""
    idle = [h.raw_socket(d.sock) for _ in range(64)]
    time.sleep(0.2)
    t0 = time.monotonic()
    refused = 0
    while True:
        h.check(time.monotonic() - t0 < IDLE_S + 5, "never served")
        s = h.raw_socket(d.sock)
        try:
            s.sendall(req("status"))
        except (BrokenPipeError, ConnectionResetError):
            pass    # refused: its error line is still there to read
        r = json.loads(h.read_line(s))
        if "result" in r:
            break
        h.check(r["error"]["data"]["limit"] == "max_clients", "refusal %r" % r)
        refused += 1
        s.close()
        time.sleep(0.1)
    served = time.monotonic() - t0
    r0 = json.loads(h.read_line(idle[0]))
    h.check(r0["error"]["data"]["limit"] == "max_clients" and
            h.read_line(idle[0]) == b"", "the oldest idle one: %r" % r0)
    r1 = json.loads(h.read_line(idle[-1]))
    cut = time.monotonic() - t0 + 0.2
    h.check(r1["error"]["data"]["limit"] == "first_request_s",
            "an idle connection: %r" % r1)
    s.close()
    for i in idle:
        i.close()
    h.check(served <= 1.5, "served after %.2f s" % served)
    print("test_service_limits: 64 idle connections; a new client served "
          "after %.2f s (%d refusals), the oldest idle one closed for it; "
          "the others cut after %.2f s (first_request_s %d)" %
          (served + 0.2, refused, cut, IDLE_S))


def uid_conns(path, n, uid):
    """n connections (as uid when given, in a forked child), a status on
    each: their first reply lines."""
    rfd, wfd = os.pipe()
    pid = os.fork() if uid is not None else 0
    if pid:
        os.close(wfd)
        with os.fdopen(rfd) as f:
            out = f.read()
        os.waitpid(pid, 0)
        return json.loads(out)
    os.close(rfd)
    out, socks = [], []
    try:
        if uid is not None:
            os.setgid(uid)
            os.setuid(uid)
        for _ in range(n):
            s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            s.connect(path)
            s.settimeout(10)
            try:
                s.sendall(req("status"))
            except (BrokenPipeError, ConnectionResetError):
                pass
            line = h.read_line(s)
            out.append(json.loads(line) if line else None)
            socks.append(s)
    except Exception as e:
        out.append({"exception": repr(e)})
    os.write(wfd, json.dumps(out).encode())
    os.close(wfd)
    if uid is None:
        for s in socks:
            s.close()
        return out
    os._exit(0)


def per_uid(d, tmp, cap):
    """cap + 1 connections of one uid: the last is refused. As root the
    test runs them as nobody (uid 65534), root being exempt."""
    uid = None
    if os.geteuid() == 0:
        os.chmod(tmp, 0o755)
        os.chmod(d.tmp, 0o755)
        os.chmod(d.sock, 0o666)
        uid = 65534
        roots = [h.raw_socket(d.sock) for _ in range(cap + 2)]
        for s in roots:
            h.check("result" in h.rpc(s, {"jsonrpc": "2.0", "id": 1,
                                          "method": "status"}),
                    "root refused")
    out = uid_conns(d.sock, cap + 1, uid)
    h.check(all(o and "result" in o for o in out[:cap]), "first %d: %r" %
            (cap, out[:cap]))
    h.check(out[cap]["error"]["code"] == -32007 and
            out[cap]["error"]["data"]["limit"] == "max_clients_per_uid",
            "connection %d: %r" % (cap + 1, out[cap]))
    if uid is not None:
        for s in roots:
            s.close()
    print("test_service_limits: uid %d: connection %d refused "
          "(max_clients_per_uid %d), root exempt" %
          (os.geteuid() if uid is None else uid, cap + 1, cap))


def input_budget(d):
    """A 6 MB line with max_input_bytes 4M: cut with -32007 once it holds
    more than the budget; another client is served meanwhile."""
    s = h.raw_socket(d.sock)
    buf = [b""]
    h.rpc(s, {"jsonrpc": "2.0", "id": 0, "method": "hello"}, buf)
    try:
        s.sendall(b'{"jsonrpc":"2.0","id":1,"method":"status","params":{"x":"' +
                  b"a" * (6 << 20) + b'"}}\n')
    except (BrokenPipeError, ConnectionResetError):
        pass
    r = json.loads(h.read_line(s, buf))
    h.check(r["error"]["code"] == -32007 and
            r["error"]["data"]["limit"] == "max_input_bytes" and
            r["error"]["data"]["max"] == 4 << 20, "input budget: %r" % r)
    s.close()
    c = d.client(timeout=5)
    c.status()
    c.close()
    print("test_service_limits: a 6 MB line with max_input_bytes 4 MiB: "
          "cut holding %d bytes" % r["error"]["data"]["value"])


def csv_take(n, seed):
    """n samples at 60 Hz with an impulse about every 1.7 s."""
    rows = ["t,s"]
    for i in range(n):
        t = i / 60.0
        k = round(t / 1.7 + seed * 0.01)
        rows.append("%.6f,%.6f" % (t, math.exp(-((t - k * 1.7) ** 2) / 0.01)
                                   + 0.001 * ((i * 7 + seed) % 13)))
    return "\n".join(rows) + "\n"


def long_job(rid, ref, new, k):
    """A long correspond, never cached (its params differ by k)."""
    return req("correspond", {"ref": ref, "new": new,
                              "params": {"full_max_cells": 16777216 + k}}, rid)


class Replies:
    """Reads reply lines of a raw socket on a thread: (id, time)."""

    def __init__(self, s, n, t0, wait_s=120):
        self.s, self.n, self.t0, self.got = s, n, t0, []
        self.wait_s = wait_s
        self.t = threading.Thread(target=self.loop, daemon=True)
        self.t.start()

    def loop(self):
        buf = [b""]
        self.s.settimeout(self.wait_s)
        while len(self.got) < self.n:
            line = h.read_line(self.s, buf)
            if not line:
                return
            r = json.loads(line)
            self.got.append((r["id"], time.monotonic() - self.t0,
                             "error" in r))


def cancel_and_fair(d):
    c = d.client(timeout=120)
    ref = c.take_import("long ref", "reference", csv=csv_take(40000, 1))
    new = c.take_import("long new", "new", csv=csv_take(40000, 2))
    t0 = time.monotonic()
    c.correspond(ref["id"], new["id"], params={"full_max_cells": 16777216})
    one = time.monotonic() - t0
    if os.environ.get("RT_ONLY") == "fair":
        return fair(d, ref, new, one)
    small = {"t": [0, 1, 2, 3], "s": [0, 1, 0, 0]}
    tiny = {"t": [0, 1, 2, 3], "s": [0, 0, 1, 0]}

    # A client queues four and leaves: three are dropped.
    a = h.raw_socket(d.sock)
    a.sendall(b"".join(long_job(i, ref["id"], new["id"], i)
                       for i in range(1, 5)))
    time.sleep(0.3)
    a.close()
    time.sleep(0.2)
    t0 = time.monotonic()
    try:
        c.correspond(small, tiny)
    except h.retimed_client.RPCError:
        pass    # 4 samples may match nothing: the answer is what counts
    waited = time.monotonic() - t0
    with open(d.log) as f:
        dropped = "3 queued jobs dropped" in f.read()
    print("test_service_limits: a client left with 4 long jobs queued "
          "(%.2f s each): %s, another's correspond answered after "
          "%.2f s" % (one, "3 dropped" if dropped else "none dropped",
                      waited))
    h.check(dropped, "the queued jobs were not dropped")
    h.check(waited < 2.5 * one + 1, "small correspond waited %.1f s "
            "(one long job %.1f s)" % (waited, one))
    fair(d, ref, new, one)
    c.close()


def fair(d, ref, new, one):
    """Two clients: four jobs, then two; they alternate. one: a job's
    duration, measured: the six take about 6 one (21 s each under ASan on
    a busy machine, 128 s: a fixed 120 s wait cut the last reply off)."""
    hang = 12 * one + 30
    a, b = h.raw_socket(d.sock), h.raw_socket(d.sock)
    t0 = time.monotonic()
    ra, rb = Replies(a, 4, t0, hang), Replies(b, 2, t0, hang)
    a.sendall(b"".join(long_job(i, ref["id"], new["id"], 100 + i)
                       for i in range(1, 5)))
    time.sleep(0.2)
    b.sendall(b"".join(long_job(i, ref["id"], new["id"], 200 + i)
                       for i in range(1, 3)))
    ra.t.join(hang)
    rb.t.join(hang)
    order = sorted([("a", i, t) for i, t, _ in ra.got] +
                   [("b", i, t) for i, t, _ in rb.got], key=lambda x: x[2])
    who = "".join(o[0] for o in order)
    h.check(len(order) == 6, "replies %r" % order)
    print("test_service_limits: completion order of a's 4 and b's 2 long "
          "jobs: %s (FIFO would be aaaabb); b done after %.1f s of %.1f s" %
          (who, rb.got[-1][1], order[-1][2]))
    h.check(who == "ababaa", "completion order %s" % who)
    a.close()
    b.close()


def size_cap(tmp):
    d = h.Daemon(os.path.join(tmp, "cap"), name="retimed-cap",
                 args=["--set", "server.max_correspond_cells=1000000"])
    os.makedirs(d.tmp)
    d.start()
    c = d.client()
    h.check(c.server_info["limits"]["max_correspond_cells"] == 1000000,
            "hello: %r" % c.server_info["limits"])
    sig = {"t": [i / 60 for i in range(2000)],
           "s": [float(i % 97 == 0) for i in range(2000)]}
    t0 = time.monotonic()
    e = h.expect_error(h.retimed_client.RPCError, c.correspond, sig, sig)
    h.check(e.code == -32007 and e.data["limit"] == "max_correspond_cells"
            and e.data["ref_samples"] == 2000 and
            e.data["new_samples"] == 2000 and e.data["max"] == 1000000 and
            e.data["value"] == 4000000, "size cap: %r" % e)
    print("test_service_limits: correspond 2000 x 2000 over "
          "max_correspond_cells 1e6: -32007 in %.3f s: %s" %
          (time.monotonic() - t0, e))
    h.check(d.stop() == 0, "retimed did not exit 0")


def main(tmp):
    only = os.environ.get("RT_ONLY")     # e.g. against an older build
    if only == "huge":
        huge_lines(tmp)
        return
    if only == "stop":
        stop_drops_queued_lines(tmp)
        return
    if only in ("jobs", "fair"):
        d = h.Daemon(os.path.join(tmp, "jobs"), name="retimed-jobs")
        os.makedirs(d.tmp)
        cancel_and_fair(d.start())
        return
    size_cap(tmp)
    root = os.geteuid() == 0
    # Not as root, the test's own 64 connections would meet the uid cap:
    # that is then tested on a daemon of its own.
    d = h.Daemon(os.path.join(tmp, "idle"), name="retimed-idle",
                 args=["--set", "server.first_request_s=%d" % IDLE_S,
                       "--set", "server.partial_line_s=%d" % IDLE_S,
                       "--set", "server.max_clients_per_uid=%d" %
                       (4 if root else 100),
                       "--set", "server.max_input_bytes=4M"])
    os.makedirs(d.tmp)
    d.start()
    partial_line(d)
    idle_connections(d)
    if root:
        per_uid(d, tmp, 4)
    else:
        u = h.Daemon(os.path.join(tmp, "uid"), name="retimed-uid",
                     args=["--set", "server.max_clients_per_uid=4"])
        os.makedirs(u.tmp)
        per_uid(u.start(), tmp, 4)
        h.check(u.stop() == 0, "retimed did not exit 0")
    input_budget(d)
    cancel_and_fair(d)
    h.check(d.stop() == 0, "retimed did not exit 0")
    huge_lines(tmp)
    stop_drops_queued_lines(tmp)


if __name__ == "__main__":
    h.run(main, limit_s=400)
