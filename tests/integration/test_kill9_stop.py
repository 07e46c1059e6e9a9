"""test_kill9_stop.py: kill -9 of the daemon during the save that ends a
live take (take.stop), many times (RT_KILL9_STOP_RUNS, default 30), each
time restarting on the same state directory with the virtual camera
(fixtures/demo/ref.rtv in real time): a take whose take.stop was answered
is never lost and is exactly what the answer said (same samples,
duration, columns); no take is ever corrupt (the daemon finds no broken
take at start, every take's signals are whole, finite, strictly
increasing); tmp/ is emptied at start. The kill lands at a random instant
within 1.3 times the measured length of a take.stop (test_kill9.py does
the same for take.import, take.rename and take.delete)."""

import math
import os
import random
import time

import harness as h

REF = os.path.join(h.DEMO, "ref.rtv")
COLUMNS = ["s", "s_mag", "s_vy", "s_vx", "s_mag_left", "s_vy_left",
           "s_vx_left", "s_mag_right", "s_vy_right", "s_vx_right"]


def verify(d, c, expect):
    """Every acknowledged take is there as acknowledged; every take is
    whole. Returns the number of takes found."""
    with open(d.log) as f:
        log = f.read()
    h.check("is broken" not in log, "a broken take was found:\n" + log[-2000:])
    takes = {t["id"]: t for t in c.take_list()}
    for tid, want in expect.items():
        h.check(tid in takes, "acknowledged take %s lost" % tid)
        got = takes[tid]
        for k in ("n_samples", "duration_s", "columns", "name", "state"):
            h.check(got[k] == want[k], "take %s: %s is %r, acknowledged %r"
                    % (tid, k, got[k], want[k]))
    for tid, t in takes.items():
        h.check(t["state"] == "saved" and t["columns"] == COLUMNS and
                t["n_samples"] >= 2, "take %s is not whole: %r" % (tid, t))
        sig = c.take_get(tid, signals=True)["signals"]
        ts = sig["t"]
        h.check(len(ts) == t["n_samples"] and
                all(len(sig["columns"][k]) == len(ts) for k in COLUMNS),
                "take %s: signals cut" % tid)
        h.check(all(b > a for a, b in zip(ts, ts[1:])) and
                all(math.isfinite(x) for k in COLUMNS
                    for x in sig["columns"][k]),
                "take %s: signals not finite or not increasing" % tid)
    h.check(os.listdir(os.path.join(d.state, "tmp")) == [],
            "tmp/ not emptied at start")
    return len(takes)


def start(tmp):
    d = h.Daemon(tmp, source=REF, loop=1, name="retimed").start()
    c = d.client()
    return d, c


def record_for(c, d, k, rnd):
    d.wait_stream(c)
    t = c.take_start(rnd.choice(["reference", "new"]), "take%d" % k)
    time.sleep(rnd.uniform(0.3, 1.5))
    return t["id"]


def where(state, tid):
    """Where the kill left the save, read off the disk before restart."""
    if os.path.isdir(os.path.join(state, "takes", tid)):
        return "committed"
    stage = os.path.join(state, "tmp", tid)
    if os.path.isdir(stage):
        return "staging: " + (",".join(sorted(os.listdir(stage))) or "empty")
    return "not started"


def main(tmp):
    runs = int(os.environ.get("RT_KILL9_STOP_RUNS", "30"))
    rnd = random.Random(4321)
    expect = {}
    # How long take.stop takes here (a 1 s take: ~60 rows, 3 fsyncs).
    d, c = start(tmp)
    lat = []
    for k in range(3):
        record_for(c, d, -k, random.Random(k))
        t0 = time.monotonic()
        t = c.take_stop()
        lat.append(time.monotonic() - t0)
        expect[t["id"]] = t
    op_s = max(lat) * 1.3
    d.stop()
    counts = {}
    pending = None      # (id, where the kill left it) of a cut take.stop

    def settle(c):
        # A cut take.stop: the take is whole if the rename had happened
        # (the commit point), absent otherwise.
        tid, at = pending
        listed = {t["id"] for t in c.take_list()}
        if at == "committed":
            h.check(tid in listed, "take %s committed on disk before the "
                    "kill, lost at restart" % tid)
            expect[tid] = c.take_get(tid)["take"]
        else:
            h.check(tid not in listed, "take %s (%s at the kill) listed"
                    % (tid, at))

    for k in range(1, runs + 1):
        d, c = start(tmp)
        if pending is not None:
            settle(c)
        verify(d, c, expect)
        pending = None
        tid = record_for(c, d, k, rnd)
        s = h.raw_socket(d.sock)
        s.sendall(b'{"jsonrpc":"2.0","id":1,"method":"take.stop"}\n')
        time.sleep(rnd.uniform(0, op_s))
        d.kill9()
        r = h.first_reply(s)
        c.close()
        at = where(d.state, tid)
        if r is not None:
            h.check("result" in r and r["result"]["take"]["id"] == tid,
                    "take.stop: %r" % r)
            h.check(at == "committed", "take.stop answered, take %s is "
                    "%s on disk" % (tid, at))
            expect[tid] = r["result"]["take"]
            at = "acknowledged"
        else:
            pending = (tid, at)
            at = "cut, " + at
        counts[at] = counts.get(at, 0) + 1
    d, c = start(tmp)
    if pending is not None:
        settle(c)
    n = verify(d, c, expect)
    h.check(d.stop() == 0, "exit status")
    print("test_kill9_stop: %d kill -9 runs during take.stop: %r; take.stop "
          "~%.0f ms (max of 3); %d takes at the end, all %d expected there; "
          "lost 0, corrupt 0" % (runs, counts, op_s * 1000 / 1.3, n,
                                  len(expect)))
    cut = sum(v for k, v in counts.items() if k.startswith("cut"))
    h.check(counts.get("acknowledged", 0) > 0 and cut > 0,
            "every kill landed on the same side of the reply: the test "
            "tested nothing (%r)" % counts)


if __name__ == "__main__":
    h.run(main, limit_s=240)
