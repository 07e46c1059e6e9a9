"""test_load.py: the daemon under load (docs/reliability.md, "Load"):
64 clients (4 processes x 16 connections, raw Unix sockets) each issue a
bounded loop of status, take.list and take.get (RT_LOAD_REQUESTS each,
default 150, 50-150 ms apart), while a take records from the virtual
camera (fixtures/demo/ref.rtv at 59.94 fps, real time), while
correspondences of two imported 60 s takes (3600 x 3600 samples) run back
to back on the worker, and while one more client sends take.get with
signals (~70 KiB replies) and never reads. The daemon runs with
--set server.max_clients=66 (64 + the stalled client + the controller;
the default is 64, and a 67th connection is refused). Asserts: the take
lost no frame (drops ring and capture 0, no camera error, no gap flag,
a sample for every frame of its duration); the stalled client's
requests stopped being run once 256 KiB waited for it (below its 16 MiB
cap), it was disconnected after --set server.client_stall_s=2 s with
nothing taken (30 s by default), and nobody else was; every request of the 64 clients was answered with a result, in
order; every correspondence under load gave the same pairs as the one
run before the load. Prints p50/p99/max latency per method.
RT_LOAD_CORRESPOND=0 leaves the correspondences out (for comparison).

The camera's analysis runs at the named low-cost setting (ultrafast
320x180), which this test's load budget was set for: at the default (fine
256x144, about four times the CPU a frame) the analysis thread of a daemon
under this load, on the shared 2-core test machine at normal scheduling,
lost 240 of ~1040 frames (ring drops; 2026-12-24). What the default
sustains alone is tests/bench_capture's (capture/README.md, "Figures").
RT_LOAD_DEFAULT_ANALYSIS=1 runs the default instead."""

import json
import math
import multiprocessing
import os
import random
import re
import selectors
import socket
import threading
import time

import harness as h

REF = os.path.join(h.DEMO, "ref.rtv")
N_CLIENTS = 64
N_PROCS = 4
REQUESTS = int(os.environ.get("RT_LOAD_REQUESTS", "150"))
CORRESPOND = os.environ.get("RT_LOAD_CORRESPOND", "1") != "0"
THINK_S = (0.05, 0.15)
OUT_CAP = 16777216
STALL_S = 2           # --set server.client_stall_s
BACKLOG = 262144      # daemon/client.c: requests wait past this
RATE = 60.0


# ---- two 60 s takes with known impulses ----

def synth_pair(seed=5):
    """Impulses every 0.6-2 s over 60 s; the new take has each one moved
    by up to +-0.2 s (order kept). Biphasic taps, noise at ~5 %."""
    rnd = random.Random(seed)
    times, t = [], 1.0
    while t < 58.5:
        times.append(t)
        t += rnd.uniform(0.6, 2.0)
    moved, last = [], 0.5
    for t in times:
        m = max(t + rnd.uniform(-0.2, 0.2), last + 0.45)
        moved.append(m)
        last = m

    def render(imp, seed2):
        r = random.Random(seed2)
        n = int(60 * RATE)
        s = [r.gauss(0, 0.05) for _ in range(n)]
        for c in imp:
            a = r.uniform(0.7, 1.3)
            k0 = int(c * RATE)
            for k in range(max(0, k0 - 6), min(n, k0 + 7)):
                x = (k / RATE - c) * RATE / 1.5
                s[k] += a * -x * math.exp(-x * x / 2)
        rows = ["t,s"] + ["%.6f,%.6f" % (k / RATE, v) for k, v in enumerate(s)]
        return "\n".join(rows) + "\n"

    return render(times, seed + 1), render(moved, seed + 2), len(times)


# ---- the 64 clients ----

METHODS = ("status", "take.list", "take.get")


def load_proc(sock_path, n_conn, take_id, ready, go, out, seed):
    """n_conn connections in one selector loop; each does REQUESTS
    request/reply rounds. Puts {method: [latency s]}, errors into out."""
    rnd = random.Random(seed)
    sel = selectors.DefaultSelector()
    conns = []
    errors = []
    lat = {m: [] for m in METHODS}
    sent_at = []        # (send time, latency): CLOCK_MONOTONIC, any process
    for i in range(n_conn):
        s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        s.connect(sock_path)
        s.sendall(b'{"jsonrpc":"2.0","id":0,"method":"hello","params":'
                  b'{"client":"test_load","protocol":1}}\n')
        conns.append({"s": s, "buf": b"", "n": 0, "sent": None,
                      "next": 0.0, "method": None, "await": 0})
    for c in conns:     # the hello replies
        while b"\n" not in c["buf"]:
            c["buf"] += c["s"].recv(65536)
        line, c["buf"] = c["buf"].split(b"\n", 1)
        if "result" not in json.loads(line):
            errors.append("hello: %r" % line[:200])
    ready.put(n_conn)
    go.wait()
    t0 = time.monotonic()
    for c in conns:
        c["s"].setblocking(False)
        sel.register(c["s"], selectors.EVENT_READ, c)
        c["next"] = t0 + rnd.uniform(0, THINK_S[1])
    left = len(conns)
    while left:
        now = time.monotonic()
        for c in conns:
            if c["sent"] is None and c["n"] < REQUESTS and c["next"] <= now:
                m = METHODS[c["n"] % 3]
                params = {"id": take_id} if m == "take.get" else None
                req = {"jsonrpc": "2.0", "id": c["n"] + 1, "method": m}
                if params:
                    req["params"] = params
                c["method"] = m
                c["sent"] = time.monotonic()
                try:
                    c["s"].sendall(json.dumps(req).encode() + b"\n")
                except OSError as e:
                    errors.append("send: %r" % e)
                    c["n"] = REQUESTS
                    c["sent"] = None
                    left -= 1
        waits = [c["next"] - now for c in conns
                 if c["sent"] is None and c["n"] < REQUESTS]
        timeout = max(0.0, min(waits)) if waits else 1.0
        for key, _ in sel.select(min(timeout, 1.0)):
            c = key.data
            try:
                chunk = c["s"].recv(1 << 20)
            except BlockingIOError:
                continue
            except OSError as e:
                chunk = b""
                errors.append("recv: %r" % e)
            if not chunk:
                if c["n"] < REQUESTS:
                    errors.append("connection %d closed after %d requests"
                                  % (conns.index(c), c["n"]))
                    c["n"] = REQUESTS
                    left -= 1
                sel.unregister(c["s"])
                continue
            c["buf"] += chunk
            while b"\n" in c["buf"] and c["sent"] is not None:
                line, c["buf"] = c["buf"].split(b"\n", 1)
                done = time.monotonic()
                r = json.loads(line)
                if r.get("id") != c["n"] + 1 or "result" not in r:
                    errors.append("%s: %r" % (c["method"], line[:200]))
                lat[c["method"]].append(done - c["sent"])
                sent_at.append((c["sent"], done - c["sent"]))
                c["n"] += 1
                c["sent"] = None
                c["next"] = done + rnd.uniform(*THINK_S)
                if c["n"] == REQUESTS:
                    left -= 1
    for c in conns:
        c["s"].close()
    out.put({"lat": lat, "errors": errors, "wall": time.monotonic() - t0,
             "sent_at": sent_at})


# ---- the stalled client ----

class Stalled:
    """Sends take.get with signals and never reads, until cut off."""

    def __init__(self, d, take_id):
        self.s = h.raw_socket(d.sock)
        self.s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        self.req = json.dumps({"jsonrpc": "2.0", "id": 1, "method": "take.get",
                               "params": {"id": take_id, "signals": True}}
                              ).encode() + b"\n"
        self.sent = 0
        self.cut = False
        self.t_start = self.t_end = None
        self.t = threading.Thread(target=self.run, daemon=True)

    def run(self):
        self.s.settimeout(2)
        self.t_start = time.monotonic()
        try:
            for _ in range(2000):
                self.s.sendall(self.req)
                self.sent += 1
                time.sleep(0.01)
        except (BrokenPipeError, ConnectionResetError):
            self.cut = True
        except socket.timeout:
            pass
        self.t_end = time.monotonic()

    def finish(self):
        self.t.join(30)
        got, closed = 0, False
        self.s.settimeout(2)
        try:
            while True:
                chunk = self.s.recv(1 << 20)
                if not chunk:
                    closed = True
                    break
                got += len(chunk)
        except ConnectionResetError:
            closed = True
        except socket.timeout:
            pass
        self.s.close()
        return closed, got


# ---- figures ----

def quantile(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))]


def cpu_s(pid):
    with open("/proc/%d/stat" % pid) as f:
        v = f.read().rsplit(")", 1)[1].split()
    return (int(v[11]) + int(v[12])) / os.sysconf("SC_CLK_TCK")


def machine():
    model = "?"
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    with open("/proc/loadavg") as f:
        load = f.read().split()[0]
    return "%d cores (nproc), %s, load average %s at start" % (
        os.cpu_count(), model, load)


def main(tmp):
    print("test_load: " + machine())
    analysis = [] if os.environ.get("RT_LOAD_DEFAULT_ANALYSIS") == "1" else \
        ["--set", "analysis.preset=ultrafast", "--set", "analysis.size=320"]
    d = h.Daemon(tmp, source=REF, loop=1,
                 args=["--set", "server.max_clients=%d" % (N_CLIENTS + 2),
                       "--set", "server.max_clients_per_uid=%d" % (N_CLIENTS + 2),
                       "--set", "server.client_stall_s=%g" % STALL_S] + analysis
                 ).start()
    ctrl = d.client(timeout=120)
    h.check(ctrl.server_info["limits"]["max_clients"] == N_CLIENTS + 2 and
            ctrl.server_info["limits"]["client_out_bytes"] == OUT_CAP,
            "limits %r" % ctrl.server_info["limits"])
    ref_csv, new_csv, n_imp = synth_pair()
    ref = ctrl.take_import("ref 60 s", "reference", csv=ref_csv)
    new = ctrl.take_import("new 60 s", "new", csv=new_csv)
    h.check(ref["n_samples"] == 3600 and new["n_samples"] == 3600,
            "imports %r %r" % (ref, new))
    t0 = time.monotonic()
    base = ctrl.correspond(ref["id"], new["id"])
    base_s = time.monotonic() - t0
    h.check(len(base["pairs"]) >= 0.8 * n_imp,
            "baseline correspondence: %d pairs of %d impulses" %
            (len(base["pairs"]), n_imp))
    reply_bytes = len(json.dumps(ctrl.take_get(ref["id"], signals=True)))

    # The 64 clients, connected and waiting.
    ready, out, go = (multiprocessing.Queue(), multiprocessing.Queue(),
                      multiprocessing.Event())
    per = N_CLIENTS // N_PROCS
    procs = [multiprocessing.Process(
        target=load_proc, args=(d.sock, per, new["id"], ready, go, out, i),
        daemon=True) for i in range(N_PROCS)]
    for p in procs:
        p.start()
    h.check(sum(ready.get(timeout=30) for _ in procs) == N_CLIENTS,
            "load clients did not connect")
    stalled = Stalled(d, ref["id"])
    time.sleep(0.2)
    h.check(ctrl.status()["clients"] == N_CLIENTS + 2,
            "clients %r" % ctrl.status()["clients"])
    extra = h.raw_socket(d.sock)
    r = json.loads(h.read_line(extra))
    h.check(r["error"]["data"]["limit"] == "max_clients",
            "connection 67: %r" % r)
    extra.close()

    # Record, correspond, load.
    d.wait_stream(ctrl)
    cam0 = ctrl.status()["camera"]
    take = ctrl.take_start("reference", "under load")
    cpu0, wall0 = cpu_s(d.proc.pid), time.monotonic()
    go.set()
    stalled.t.start()
    corr = []
    results = []
    # The children exit once their results are read: read them meanwhile.
    collect = threading.Thread(target=lambda: results.extend(
        out.get(timeout=100) for _ in procs), daemon=True)
    collect.start()
    while CORRESPOND and (collect.is_alive() or not corr):
        t1 = time.monotonic()
        res = ctrl.correspond(ref["id"], new["id"], params={
            "full_max_cells": 16777216 + len(corr) + 1})   # not cached
        corr.append(time.monotonic() - t1)
        h.check(res["pairs"] == base["pairs"],
                "correspondence %d under load differs" % len(corr))
    collect.join()
    h.check(len(results) == N_PROCS, "results of %d processes" % len(results))
    for p in procs:
        p.join(10)
    load_wall = max(r["wall"] for r in results)
    all_wall = time.monotonic() - wall0
    cpu = cpu_s(d.proc.pid) - cpu0
    stop = ctrl.take_stop()
    cam = ctrl.status()["camera"]
    closed, got = stalled.finish()

    with open(d.log) as f:
        log = f.read()
    cuts = re.findall(r"stopped reading: (\d+) bytes untaken for ([\d.]+) s",
                      log)
    errors = [e for r in results for e in r["errors"]]
    lat = {m: [x for r in results for x in r["lat"][m]] for m in METHODS}
    n = sum(len(v) for v in lat.values())
    allv = [x for v in lat.values() for x in v] or [0]
    print("test_load: %d clients x %d requests = %d answered in %.1f s "
          "(%.0f req/s), daemon CPU %.0f %% of one core" %
          (N_CLIENTS, REQUESTS, n, load_wall, n / load_wall,
           100 * cpu / all_wall))
    for m, v in list(lat.items()) + [("all", allv)]:
        print("test_load:   %-9s n=%5d  p50 %6.2f ms  p99 %6.2f ms  max "
              "%6.2f ms" % (m, len(v), 1000 * quantile(v or [0], 0.5),
                            1000 * quantile(v or [0], 0.99),
                            1000 * max(v or [0])))
    # The others' latency while the stalled client sends (its requests
    # wait once 256 KiB are queued for it) and the rest of the time.
    win = [(t, l) for r in results for t, l in r["sent_at"]]
    during = [l for t, l in win if stalled.t_start <= t <= stalled.t_end]
    rest = [l for t, l in win if not stalled.t_start <= t <= stalled.t_end]
    for what, v in (("while the stalled client sends (%.1f s)" %
                     (stalled.t_end - stalled.t_start), during),
                    ("the rest of the time", rest)):
        print("test_load:   %s: n=%d  p50 %.2f ms  p99 %.2f ms  max %.2f ms"
              % (what, len(v), 1000 * quantile(v or [0], 0.5),
                 1000 * quantile(v or [0], 0.99), 1000 * max(v or [0])))
    print("test_load: take %.2f s, %d samples, drops %r, camera errors %d; "
          "%d correspondences 3600 x 3600 under load (%d pairs of %d "
          "impulses), %.2f-%.2f s each (%.2f s before the load)" %
          (stop["duration_s"], stop["n_samples"], stop["drops"],
           cam["errors"] - cam0["errors"], len(corr), len(base["pairs"]),
           n_imp, min(corr or [0]), max(corr or [0]), base_s))
    print("test_load: stalled client: %d take.get sent, cut with %s bytes "
          "untaken for %s s (cap %d, replies of %d bytes), %d bytes read "
          "after" % (stalled.sent, cuts[0][0] if cuts else None,
                     cuts[0][1] if cuts else None, OUT_CAP, reply_bytes, got))
    # The take: every frame.
    h.check(stop["state"] == "saved" and stop["drops"]["ring"] == 0 and
            stop["drops"]["capture"] == 0, "take %r" % stop)
    h.check(cam["errors"] == cam0["errors"] and
            cam["drops"] == cam0["drops"], "camera %r -> %r" % (cam0, cam))
    frames = stop["duration_s"] * h.FPS
    h.check(stop["n_samples"] >= frames - 1 and stop["duration_s"] > 8,
            "%d samples in %.3f s (%.1f frames)" % (stop["n_samples"],
                                                    stop["duration_s"], frames))
    csv = [l for l in ctrl.take_export(stop["id"])["csv"].splitlines()
           if not l.startswith("#")]     # the take's name, role, ...
    h.check(all(l.endswith(",0") for l in csv[1:]), "a gap in the take")
    # The stalled client: held below its cap (its requests wait), then cut
    # for taking nothing, alone.
    h.check(closed and len(cuts) == 1 and
            int(cuts[0][0]) < BACKLOG + 2 * reply_bytes and got < OUT_CAP,
            "stalled client: closed %r, cut-offs %r, %d bytes read, sent %d"
            % (closed, cuts, got, stalled.sent))
    # Everyone else: answered.
    h.check(not errors, "%d errors, first %r" % (len(errors), errors[:3]))
    h.check(n == N_CLIENTS * REQUESTS, "%d answers of %d" %
            (n, N_CLIENTS * REQUESTS))
    h.check(d.stop() == 0, "exit status")


if __name__ == "__main__":
    h.run(main, limit_s=120)
