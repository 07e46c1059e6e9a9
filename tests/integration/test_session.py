"""test_session.py: a whole session against the real daemon, with both
clients: the virtual camera replays fixtures/demo/ref.rtv and the Python
client records the reference take (t = 0 at the replay's first frame);
the daemon restarts replaying new.rtv and retimectl (the C client)
records the new take. Each live take must equal the offline analysis of
the same recording (take.import of the .rtv: capture/extract.h) sample
for sample: same count, times within 10 us, values within 1e-2. Both
clients correspond and retime (the bouncing ball's curves) and must agree
with each other and with retimectl's offline answer on the exported
takes; the daemon restarts once more and the takes and the results are
the same. The authors' signals (fixtures/bouncing_ball_retiming) imported
as CSV retime exactly as `retimectl retime` does offline. Also: busy,
events, the take methods (rename, export, delete)."""

import json
import os
import time

import harness as h
from retimed_client import Busy, NoSuchTake, NotRecording

REF_FRAMES, NEW_FRAMES = 174, 186


def same_as_offline(c, live, rtv):
    """The live take against the offline analysis of its recording."""
    imp = c.take_import("offline", live["role"], path=rtv)
    a = c.take_get(live["id"], signals=True)["signals"]
    b = c.take_get(imp["id"], signals=True)["signals"]
    h.check(len(a["t"]) == len(b["t"]),
            "live %d samples, offline %d" % (len(a["t"]), len(b["t"])))
    dt = max(abs(x - y) for x, y in zip(a["t"], b["t"]))
    h.check(dt < 1e-5, "live times off by %.3g s from t = 0" % dt)
    for col in b["columns"]:
        x, y = a["columns"][col], b["columns"][col]
        scale = max(abs(v) for v in y) or 1
        dv = max(abs(p - q) for p, q in zip(x, y))
        h.check(dv <= 1e-2 * scale, "column %s differs by %.3g (scale %.3g)"
                % (col, dv, scale))
    c.take_delete(imp["id"])


def record_reference(tmp):
    d = h.Daemon(tmp, source=os.path.join(h.DEMO, "ref.rtv")).start()
    c = d.client()
    w = d.client()
    w.subscribe(["take", "signal"], signal_rate_hz=10)
    ref = h.record(c, d, "reference", "ref", REF_FRAMES, frame_at_t0=3,
                   scene_fps=h.FPS)
    h.check(abs(ref["n_samples"] - (REF_FRAMES - 1)) <= 2,
            "reference: %d samples" % ref["n_samples"])
    h.check(ref["state"] == "saved" and ref["columns"][0] == "s",
            "reference: %r" % ref)
    same_as_offline(c, ref, os.path.join(h.DEMO, "ref.rtv"))
    states = [e.params["state"] for e in w.poll_events(0.5)
              if e.method == "event.take"]
    h.check(states[:3] == ["started", "stopped", "saved"],
            "event.take states %r" % states)
    # Busy and not recording.
    s = d.wait_stream(c)
    c.take_start("reference", "again", playback_start_us=s)
    h.expect_error(Busy, c.take_start, "new", "third")
    c.take_delete(c.take_stop()["id"])
    h.expect_error(NotRecording, c.take_stop)
    h.check(d.stop() == 0, "retimed did not exit 0 on SIGTERM")
    return ref


def record_new(tmp):
    d = h.Daemon(tmp, source=os.path.join(h.DEMO, "new.rtv")).start()
    c = d.client()
    s = d.wait_stream(c)
    # The C client records: t = 0 at the replay's first frame.
    dur = NEW_FRAMES / h.FPS + 0.25 - (h.now_us() - s) / 1e6
    out = h.ctl_json("record", "--role", "new", "--name", "new",
                     "--playback-start-us", str(s), "--duration",
                     "%.3f" % dur, "--frame-at-t0", "3", sock=d.sock)
    new = out.get("take", out)
    h.check(abs(new["n_samples"] - (NEW_FRAMES - 1)) <= 2,
            "new: %d samples" % new["n_samples"])
    same_as_offline(c, new, os.path.join(h.DEMO, "new.rtv"))
    return d, c, new


def analyse(d, c, ref, new):
    corr = c.correspond(ref["id"], new["id"], column="s_vy")
    h.check(corr["n_ref"] == ref["n_samples"] and
            corr["n_new"] == new["n_samples"], "correspond counts %r" % corr)
    ctl_corr = h.ctl_json("correspond", ref["id"], new["id"], "--column",
                          "s_vy", sock=d.sock)
    h.check(ctl_corr == corr, "retimectl and Python disagree on correspond")
    with open(os.path.join(h.BALL, "curves.json")) as f:
        curves = json.load(f)
    doc = c.retime(ref["id"], new["id"], curves, column="s_vy")
    out = os.path.join(d.tmp, "retimed.json")
    h.ctl("retime", "--ref", ref["id"], "--new", new["id"], "--curves",
          os.path.join(h.BALL, "curves.json"), "--column", "s_vy", "-o", out,
          "-q", sock=d.sock)
    with open(out) as f:
        h.check(json.load(f) == doc, "retimectl and Python disagree on retime")
    h.check(len(doc["matches"]) == len(corr["pairs"]) and doc["warp"] and
            doc["curves"], "retime document %r" % list(doc))
    return corr, doc


def authors_pair(d, c):
    """The authors' signals as CSV takes: the daemon's retime document is
    the one `retimectl retime` writes offline, exactly."""
    ids = []
    for role, f in (("reference", "ref.csv"), ("new", "new.csv")):
        with open(os.path.join(h.BALL, f)) as fh:
            ids.append(c.take_import(f, role, csv=fh.read(), frame_at_t0=3)["id"])
    with open(os.path.join(h.BALL, "curves.json")) as f:
        curves = json.load(f)
    doc = c.retime(ids[0], ids[1], curves)
    out = os.path.join(d.tmp, "offline.json")
    h.ctl("retime", "-q", "--ref", os.path.join(h.BALL, "ref.csv"), "--new",
          os.path.join(h.BALL, "new.csv"), "--curves",
          os.path.join(h.BALL, "curves.json"), "--ref-frame-at-t0", "3",
          "--new-frame-at-t0", "3", "-o", out)
    with open(out) as f:
        h.check(json.load(f) == doc, "daemon and offline retime differ")
    h.check(len(doc["matches"]) >= 3, "authors' pair: %d matches" %
            len(doc["matches"]))
    for i in ids:
        c.take_delete(i)


def offline_agrees(d, c, ref, new, corr):
    """The exported takes give retimectl's offline answer, to the bit."""
    paths = []
    for t in (ref, new):
        ex = c.take_export(t["id"])
        p = os.path.join(d.tmp, t["id"] + ".csv")
        with open(p, "w") as f:
            f.write(ex["csv"])
        paths.append(p)
    off = json.loads(h.ctl("correspond", paths[0], paths[1], "--column",
                           "s_vy", "--json"))
    h.check(off == corr, "offline correspondence of the exports differs:\n%s\n%s" % (json.dumps(off)[:600], json.dumps(corr)[:600]))


def take_methods(c, ref):
    t = c.take_rename(ref["id"], "ref renamed")
    h.check(t["name"] == "ref renamed" and t["id"] == ref["id"], "rename")
    got = c.take_get(ref["id"], signals=True)
    h.check(len(got["signals"]["t"]) == ref["n_samples"] and
            set(got["signals"]["columns"]) == set(ref["columns"]),
            "take.get signals")
    h.expect_error(NoSuchTake, c.take_get, "20990101-000000-0000")


def main(tmp):
    ref = record_reference(tmp)
    d, c, new = record_new(tmp)
    take_methods(c, ref)
    corr, doc = analyse(d, c, ref, new)
    offline_agrees(d, c, ref, new, corr)
    authors_pair(d, c)
    listed = [t["id"] for t in c.take_list()]
    h.check(listed == [ref["id"], new["id"]], "takes %r" % listed)
    h.check(d.stop() == 0, "retimed did not exit 0")
    # Restart without a camera: the same takes, the same answers.
    d = h.Daemon(tmp, name="retimed-3").start()
    c = d.client()
    after = {t["id"]: t for t in c.take_list()}
    h.check(list(after) == listed, "after restart: %r" % list(after))
    h.check(after[ref["id"]]["name"] == "ref renamed", "rename not kept")
    h.check(after[new["id"]]["n_samples"] == new["n_samples"],
            "new take changed")
    corr2, doc2 = analyse(d, c, ref, new)
    h.check(corr2 == corr and doc2 == doc, "results changed after restart")
    h.check(c.take_delete(ref["id"]) == ref["id"], "delete")
    h.check([t["id"] for t in c.take_list()] == [new["id"]], "after delete")
    h.check(not os.path.exists(os.path.join(d.state, "takes", ref["id"])),
            "deleted take still on disk")
    h.expect_error(NoSuchTake, c.correspond, ref["id"], new["id"])


if __name__ == "__main__":
    h.run(main, limit_s=200)
