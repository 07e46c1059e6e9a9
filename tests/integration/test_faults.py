"""test_faults.py: camera and disk faults at daemon level, each with an
assertion on its outcome (docs/reliability.md, "Faults"). The virtual
camera (tests/vv4l2/README.md, "Fault injection") replays
fixtures/demo/ref.rtv in real time, one daemon per fault, and one pass of
it is recorded as a live take from the stream start:

- corrupt frames (RT_VV4L2_CORRUPT, garbled entropy data): those the
  decoder warns about, and those that decode into a picture unlike both
  their neighbours (vision/glitch.h), are counted in status.camera.errors
  and skipped (at most 3 of the 9 pass, damage to a few blocks only); the
  take is saved, whole, its gaps flagged, and matches the offline
  analysis of the recording on s_vy and s; what passed moves s_mag by
  less than the taps' own peak;
- truncated frames (RT_VV4L2_TRUNCATE) and frames the driver flags as bad
  (RT_VV4L2_ERROR): every one counted in errors and skipped, the take
  valid and matching the clean take's impulses on s;
- sequence gaps (RT_VV4L2_DROP): every one counted in status drops.capture
  and in the take's drops.capture, the samples across them flagged;
- a camera that cannot do 60 fps (RT_VV4L2_MAX_FPS=30): the rate coerced
  to 29.97 is reported (status fps_negotiated, the take's camera.fps and
  rate_hz), a warning logged, no fps_low event, and the 30 fps take still
  matches the 60 fps offline analysis;
- the disk full while take.stop saves a live take (a 1 MiB tmpfs, filled
  up): -32005 ENOSPC with the path and the take, kept in memory and
  listed as "unsaved" (take.get gives its signals; rename and delete work
  on it; nothing half-written in takes/ or tmp/), take.save fails while
  the disk is full, the automatic retry (save_retry_s) saves it once
  there is room, sample for sample, and it survives a restart; the daemon
  still records; at exit an unsaved take gets a last try, and one that
  still does not fit is logged as lost.

Unplug and replug under another node mid-take: test_camera.py. kill -9
during take.stop's save: test_kill9_stop.py."""

import json
import math
import os
import subprocess
import time

import harness as h
import retimed_client as rc

REF = os.path.join(h.DEMO, "ref.rtv")
FRAMES = 174            # in ref.rtv
EVERY = 20              # every:20 hits slots 19, 39, ...
FRAME_S = 1 / h.FPS
SEAM_S = 2.8            # the taps are at 0.25, 1.08, 2.10, 2.52 s
with open(os.path.join(h.DEMO, "ref.json")) as f:
    TAPS_S = [i["t"] for i in json.load(f)["impulses"]]


def parse_csv(text):
    """take.export's CSV: (columns, rows) with rows as lists of floats."""
    lines = [l for l in text.splitlines() if l and not l.startswith("#")]
    cols = lines[0].split(",")
    return cols, [[float(x) for x in l.split(",")] for l in lines[1:]]


def check_whole(c, take, n_cols=10):
    """A saved take is whole: its CSV has n_samples rows of finite numbers,
    times strictly increasing; returns (columns, rows)."""
    h.check(take["state"] == "saved" and not take["interrupted"],
            "take not saved: %r" % take)
    cols, rows = parse_csv(c.take_export(take["id"])["csv"])
    h.check(cols[0] == "t" and cols[-1] == "gap" and
            len(cols) == n_cols + 2 and cols[1:-1] == take["columns"],
            "CSV columns %r, take %r" % (cols, take["columns"]))
    h.check(len(rows) == take["n_samples"] and len(rows) > 50,
            "%d rows, n_samples %d" % (len(rows), take["n_samples"]))
    h.check(all(math.isfinite(x) for r in rows for x in r),
            "a value is not finite")
    h.check(all(b[0] > a[0] for a, b in zip(rows, rows[1:])),
            "times not strictly increasing")
    return cols, rows


def no_drops(take):
    return take["drops"]["ring"] == 0 and take["drops"]["capture"] == 0


def hits(n_slots):
    """Slots of every:EVERY among the first n_slots."""
    return n_slots // EVERY


def pairs(c, ref, new, column):
    """The pairs within the first pass of the replayed file (a take also
    holds a few frames of the next pass, and the loop's seam may pair)."""
    try:
        r = c.correspond(ref, new, column=column)
    except rc.RetimedError as e:
        return repr(e)
    return [(p["ref_t"], p["new_t"]) for p in r["pairs"]
            if p["ref_t"] < SEAM_S and p["new_t"] < SEAM_S]


def at_taps(got, tol_new_s=2 * FRAME_S):
    """The four taps of fixtures/demo/ref.json, each pair's reference and
    new time within two frames of the tap (a fault may move a peak by a
    sample; the offline reference is at 60 fps)."""
    return (isinstance(got, list) and len(got) == len(TAPS_S) and
            all(abs(r - t) <= 2 * FRAME_S and abs(n - t) <= tol_new_s
                for (r, n), t in zip(got, TAPS_S)))


def tap_error(got, frame_s=FRAME_S):
    """The worst |new_t - tap| in frames, or None."""
    if not isinstance(got, list) or len(got) != len(TAPS_S):
        return None
    return round(max(abs(n - t) for (_, n), t in zip(got, TAPS_S)) /
                 frame_s, 2)


def daemon(tmp, name, env):
    d = h.Daemon(os.path.join(tmp, name), source=REF, loop=1, env=env,
                 name=name)
    os.makedirs(d.tmp)
    return d.start()


def record_pass(d, c, name):
    """One pass of the replayed take, t = 0 at the stream start; returns
    (take, camera status before, camera status after)."""
    before = c.status()["camera"]
    take = h.record(c, d, "new", name, FRAMES)
    return take, before, c.status()["camera"]


def baseline(tmp, out):
    """The clean live take and the offline analysis of the same file, as
    CSV (imported into each later daemon), and their pairs."""
    d = daemon(tmp, "clean", {})
    c = d.client()
    take, _, cam = record_pass(d, c, "clean")
    check_whole(c, take)
    h.check(no_drops(take) and cam["errors"] == 0,
            "clean take has drops or errors: %r %r" % (take["drops"], cam))
    off = c.take_import("offline", "reference", path=REF)
    out["clean_csv"] = c.take_export(take["id"])["csv"]
    out["offline_csv"] = c.take_export(off["id"])["csv"]
    s_vy = pairs(c, off["id"], take["id"], "s_vy")
    s = pairs(c, off["id"], take["id"], "s")
    # The live take is the offline analysis (test_session checks it to
    # the bit): the four taps pair with themselves. Within 1e-3 s (0.06
    # frame), not 1e-5: matches are reported at sub-frame instants (issue
    # 12), and the two takes' stamps put them on grids a hair apart, which
    # moves a peak's parabola by ~1e-4 s.
    for col, got in (("s_vy", s_vy), ("s", s)):
        h.check(at_taps(got) and all(abs(a - b) < 1e-3 for a, b in got),
                "clean take vs offline on %s: %r" % (col, got))
    h.check(d.stop() == 0, "exit status")


def frame_fault(tmp, base, name, var, report):
    """One fault every EVERY slots; the counters, the take, its pairs."""
    d = daemon(tmp, name, {var: "every:%d" % EVERY})
    c = d.client()
    off = c.take_import("offline", "reference", csv=base["offline_csv"])
    clean = c.take_import("clean", "new", csv=base["clean_csv"])
    h.check(at_taps(pairs(c, off["id"], clean["id"], "s")),
            "%s: the clean take does not pair here" % name)
    take, before, cam = record_pass(d, c, name)
    cols, rows = check_whole(c, take)
    gaps = sum(1 for r in rows if r[-1] == 1)
    with open(d.log) as f:
        log = f.read()
    res = {"take samples": take["n_samples"], "gap rows": gaps,
           "errors": cam["errors"], "drops": cam["drops"],
           "take drops": take["drops"]}
    h.check(take["drops"]["ring"] == 0 and cam["drops"]["ring"] == 0,
            "%s: ring drops %r" % (name, cam))
    if var == "RT_VV4L2_DROP":
        seen = cam["frames"] + cam["drops"]["capture"]
        want = hits(seen)
        res["injected"] = want
        h.check(cam["errors"] == 0, "%s: errors %r" % (name, cam))
        h.check(abs(cam["drops"]["capture"] - want) <= 1 and want >= 8,
                "%s: %d slots seen, %d dropped, status counts %d" %
                (name, seen, want, cam["drops"]["capture"]))
        in_take = cam["drops"]["capture"] - before["drops"]["capture"]
        h.check(take["drops"]["capture"] >= 1 and
                abs(take["drops"]["capture"] - in_take) <= 1,
                "%s: take drops %r, %d during it" % (name, take["drops"],
                                                     in_take))
        h.check(gaps >= take["drops"]["capture"],
                "%s: %d gap rows for %d drops" % (name, gaps,
                                                 take["drops"]["capture"]))
        h.check("driver dropped" in log, "%s: no log of the drops" % name)
    elif var in ("RT_VV4L2_TRUNCATE", "RT_VV4L2_ERROR"):
        # Skipped before the ring: not in frames.
        seen = cam["frames"] + cam["errors"]
        want = hits(seen)
        res["injected"] = want
        h.check(abs(cam["errors"] - want) <= 1 and want >= 8,
                "%s: %d slots seen, %d faulted, errors %d" %
                (name, seen, want, cam["errors"]))
        h.check(cam["drops"]["capture"] == 0 and
                take["drops"]["capture"] == 0, "%s: drops %r" % (name, cam))
        h.check(gaps >= 2 * (want - 2), "%s: %d gap rows for %d skipped" %
                (name, gaps, want))
        h.check(("truncated or not a JPEG" if var == "RT_VV4L2_TRUNCATE"
                 else "flagged as bad by the driver") in log,
                "%s: no log of the skipped frames" % name)
    else:   # corrupt: skipped when the decoder warns or the picture is
        # unlike both its neighbours (vision/glitch.h)
        seen = cam["frames"]
        want = hits(seen)
        res["injected"] = want
        h.check(want - 3 <= cam["errors"] <= want + 1 and want >= 8,
                "%s: %d slots seen, %d corrupt, errors %d" %
                (name, seen, want, cam["errors"]))
        h.check("does not decode or flow" in log and
                "unlike both its neighbours" in log,
                "%s: no log of the skipped frames" % name)
    # Usable: the taps of the recording are found where the offline
    # analysis of the clean file has them.
    got = pairs(c, off["id"], take["id"], "s_vy")
    res["s_vy pairs"] = len(got) if isinstance(got, list) else got
    res["s_vy worst tap error, frames"] = tap_error(got)
    h.check(at_taps(got), "%s: s_vy pairs %r, taps at %r" % (name, got,
                                                             TAPS_S))
    # And on the default column, as the clean take.
    got = pairs(c, off["id"], take["id"], "s")
    ok = at_taps(got)
    res["s pairs"] = len(got) if isinstance(got, list) else got
    res["s worst tap error, frames"] = tap_error(got)
    h.check(ok, "%s: s pairs %r, taps at %r" % (name, got, TAPS_S))
    if var == "RT_VV4L2_CORRUPT":
        # What passes both tests is damage to a few blocks: its false
        # motion stays under the taps' own peak.
        _, clean_rows = parse_csv(base["clean_csv"])
        by_t = {round(r[0], 4): r for r in clean_rows}
        i = cols.index("s_mag")
        worst = max(abs(r[i] - by_t[round(r[0], 4)][i])
                    for r in rows if round(r[0], 4) in by_t)
        peak = max(abs(r[i]) for r in clean_rows)
        res["undetected"] = want - cam["errors"]
        res["worst s_mag error"] = round(worst, 2)
        res["clean s_mag peak"] = round(peak, 2)
        h.check(worst < peak, "%s: s_mag off by %.2f where the taps peak at "
                "%.2f: %d corrupt frames analysed as pictures" %
                (name, worst, peak, want - cam["errors"]))
    h.check(d.stop() == 0, "%s: exit status" % name)
    report[name] = res


def fps_coerced(tmp, base, report):
    d = daemon(tmp, "fps30", {"RT_VV4L2_MAX_FPS": "30"})
    c = d.client()
    w = d.client()
    w.subscribe(["health"])
    off = c.take_import("offline", "reference", csv=base["offline_csv"])
    take, _, cam = record_pass(d, c, "fps30")
    check_whole(c, take)
    want = h.FPS / 2
    h.check(abs(cam["fps_negotiated"] - want) < 0.01,
            "fps_negotiated %r" % cam["fps_negotiated"])
    h.check(abs(take["camera"]["fps"] - want) < 0.01 and
            abs(take["rate_hz"] - want) < 0.3,
            "take fps %r, rate %r" % (take["camera"]["fps"], take["rate_hz"]))
    h.check(abs(take["n_samples"] - take["duration_s"] * want) <= 2,
            "%d samples in %.3f s" % (take["n_samples"], take["duration_s"]))
    h.check(no_drops(take) and cam["errors"] == 0,
            "drops %r errors %r" % (take["drops"], cam["errors"]))
    with open(d.log) as f:
        h.check("60 fps requested, driver gives 29.97 fps" in f.read(),
                "no warning about the coerced rate")
    low = [e for e in w.poll_events(0.2)
           if e.method == "event.health" and e.params["reason"] == "fps_low"]
    h.check(not low, "fps_low at the coerced rate: %r" % low)
    # Usable: the same four taps as the 60 fps analysis, within a frame
    # at 30 fps.
    got = pairs(c, off["id"], take["id"], "s_vy")
    h.check(at_taps(got, 2 / want), "30 fps take vs 60 fps offline: %r, "
            "taps at %r" % (got, TAPS_S))
    report["fps30"] = {"fps_negotiated": round(cam["fps_negotiated"], 3),
                       "rate_hz": round(take["rate_hz"], 3),
                       "take samples": take["n_samples"],
                       "s_vy pairs": len(got),
                       "s_vy worst tap error, 30 fps frames":
                       tap_error(got, 1 / want)}
    h.check(d.stop() == 0, "exit status")


def _fill(base, filler, free=8192):
    st = os.statvfs(base)
    with open(filler, "wb") as f:
        f.write(b"\0" * max(0, st.f_bavail * st.f_frsize - free))


def _unless_busy(fn, *args):
    """fn(*args), again while -32000 says the take is being written (an
    automatic retry of its save in flight)."""
    t_end = time.monotonic() + 3
    while True:
        try:
            return fn(*args)
        except rc.Busy:
            if time.monotonic() > t_end:
                raise
            time.sleep(0.05)


def _unsaved_stop(c, d, name, seconds=1.5):
    """A take recorded and stopped on the full disk: -32005 ENOSPC, kept
    in memory as "unsaved". Returns (the take as the error gives it, its
    signals as take.get gives them)."""
    take = c.take_start("new", name)
    time.sleep(seconds)
    e = h.expect_error(rc.StorageError, c.take_stop)
    h.check(e.data and e.data.get("errno") == "ENOSPC" and
            e.data.get("path", "").endswith("/takes/" + take["id"]),
            "take.stop storage error data: %r" % e.data)
    kept = e.data.get("take") or {}
    h.check(kept.get("id") == take["id"] and kept.get("state") == "unsaved"
            and kept.get("n_samples", 0) > 30, "take in the error: %r" % kept)
    h.check("kept in memory" in str(e), "error message: %s" % e)
    got = c.take_get(take["id"], signals=True)
    h.check(got["take"]["state"] == "unsaved" and
            len(got["signals"]["t"]) == kept["n_samples"],
            "take.get of the unsaved take: %r" % got["take"])
    h.check(take["id"] not in os.listdir(os.path.join(d.state, "takes")) and
            os.listdir(os.path.join(d.state, "tmp")) == [],
            "leftovers after ENOSPC")
    return kept, got["signals"]


def _disk_full_retries(base, tmp, report):
    """Full disk: the take stays listed, unsaved; renamed and deleted in
    memory; take.save fails while full; saved by the automatic retry once
    there is room, with every sample, and there after a restart."""
    d = h.Daemon(os.path.join(tmp, "full"), source=REF, loop=1,
                 name="retimed-full",
                 args=["--set", "storage.save_retry_s=1"])
    os.makedirs(d.tmp)
    d.state = os.path.join(base, "state")   # the log stays off the tmpfs
    filler = os.path.join(base, "filler")
    d.start()
    c = d.client()
    d.wait_stream(c)
    w = d.client()
    w.subscribe(["take"])
    _fill(base, filler)
    kept, sig = _unsaved_stop(c, d, "too big")
    h.check([t["state"] for t in c.take_list()] == ["unsaved"] and
            c.status()["takes_unsaved"] == 1, "take.list / status: %r" %
            c.take_list())
    h.check(c.status()["recording"] is None, "still recording")
    h.expect_error(rc.NotRecording, c.take_stop)
    e = h.expect_error(rc.StorageError, _unless_busy, c.take_save, kept["id"])
    h.check(e.data.get("take", {}).get("state") == "unsaved",
            "take.save while full: %r" % e.data)
    h.check(_unless_busy(c.take_rename, kept["id"], "renamed")["name"] ==
            "renamed", "rename of an unsaved take")
    gone, _ = _unsaved_stop(c, d, "discarded")
    h.check(_unless_busy(c.take_delete, gone["id"]) == gone["id"] and
            [t["id"] for t in c.take_list()] == [kept["id"]],
            "delete of an unsaved take: %r" % c.take_list())
    time.sleep(2.5)         # retried at least twice, still full
    with open(d.log) as f:
        h.check("still cannot be saved" in f.read(), "no retry logged")
    os.unlink(filler)
    saved = None
    t_end = time.monotonic() + 5
    while saved is None and time.monotonic() < t_end:
        for ev in w.poll_events(0.5):
            if (ev.method == "event.take" and ev.params["state"] == "saved"
                    and ev.params["take"]["id"] == kept["id"]):
                saved = ev.params["take"]
    h.check(saved is not None, "no event.take saved after room was made")
    listed = c.take_list()
    h.check([(t["id"], t["state"], t["name"]) for t in listed] ==
            [(kept["id"], "saved", "renamed")], "after the retry: %r" % listed)
    h.check(c.take_save(kept["id"])["state"] == "saved", "take.save idempotent")
    again = c.take_start("new", "fits")
    time.sleep(1.0)
    ok = c.take_stop()
    h.check(ok["state"] == "saved" and ok["n_samples"] > 30,
            "save after ENOSPC: %r" % ok)
    h.check(d.stop() == 0, "exit status")
    d2 = h.Daemon(os.path.join(tmp, "full"), name="retimed-full-after")
    d2.state = d.state
    d2.start()
    c2 = d2.client()
    after = c2.take_list()
    h.check([(t["id"], t["n_samples"]) for t in after] ==
            [(kept["id"], kept["n_samples"]), (again["id"], ok["n_samples"])],
            "after restart: %r" % after)
    csv_sig = c2.take_get(kept["id"], signals=True)["signals"]
    h.check(csv_sig["t"] == sig["t"] and
            csv_sig["columns"]["s"] == sig["columns"]["s"],
            "the retried take's samples differ from those held in memory")
    h.check(d2.stop() == 0, "exit status")
    report["disk full"] = {"take.stop": "-32005 ENOSPC, kept unsaved",
                           "unsaved take samples": kept["n_samples"],
                           "saved by the retry": True,
                           "next take samples": ok["n_samples"]}


def _disk_full_exit(base, tmp, report):
    """With the default 30 s between retries: `retimectl takes save` saves
    an unsaved take once there is room; an unsaved take gets a last save
    at exit (room made just before SIGTERM); one still unsaved at exit is
    logged lost."""
    state = os.path.join(base, "state2")
    filler = os.path.join(base, "filler")
    d = h.Daemon(os.path.join(tmp, "full"), source=REF, loop=1,
                 name="retimed-full-exit")
    d.state = state
    d.start()
    c = d.client()
    d.wait_stream(c)
    _fill(base, filler)
    byctl, _ = _unsaved_stop(c, d, "saved by retimectl")
    os.unlink(filler)
    out = subprocess.run([h.RETIMECTL, "takes", "save", byctl["id"],
                          "--socket", d.sock], capture_output=True, text=True)
    h.check(out.returncode == 0 and
            out.stdout.strip() == byctl["id"] + " saved",
            "retimectl takes save: %d %r %r" % (out.returncode, out.stdout,
                                                out.stderr))
    _fill(base, filler)
    kept, _ = _unsaved_stop(c, d, "saved at exit")
    lost, _ = _unsaved_stop(c, d, "lost at exit", seconds=5)
    # Room for the first only (its CSV, meta.json, directories: a few
    # pages more), not for the second, 3x as long: oldest first at exit.
    need = len(c.take_export(kept["id"])["csv"])
    os.unlink(filler)
    _fill(base, filler, free=need + 6 * 4096)
    h.check(d.stop() == 0, "exit status")
    with open(d.log) as f:
        log = f.read()
    h.check("take %s 'saved at exit' saved" % kept["id"] in log,
            "no save at exit logged")
    h.check("take %s 'lost at exit' was never saved" % lost["id"] in log,
            "the take lost at exit is not logged")
    os.unlink(filler)
    d2 = h.Daemon(os.path.join(tmp, "full"), name="retimed-full-exit-after")
    d2.state = state
    d2.start()
    after = d2.client().take_list()
    h.check([t["id"] for t in after] == [byctl["id"], kept["id"]],
            "after the exit save: %r" % after)
    h.check(d2.stop() == 0, "exit status")
    report["disk full at exit"] = {"saved by retimectl": 1,
                                   "saved at exit": 1, "logged lost": 1}


def disk_full(tmp, report):
    base = os.path.join(tmp, "tmpfs")
    os.makedirs(base)
    mnt = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs",
                          base], stderr=subprocess.PIPE)
    if mnt.returncode != 0:
        print("test_faults: SKIPPING disk full during take.stop (cannot "
              "mount a tmpfs: %s)" % mnt.stderr.decode().strip())
        report["disk full"] = "skipped"
        return
    try:
        _disk_full_retries(base, tmp, report)
        _disk_full_exit(base, tmp, report)
    finally:
        for x in _daemons_on(base):
            x.kill9()
        subprocess.run(["umount", base])


def _daemons_on(base):
    return [x for x in h._daemons if x.alive() and x.state.startswith(base)]


def main(tmp):
    base, report = {}, {}
    baseline(tmp, base)
    for name, var in (("corrupt", "RT_VV4L2_CORRUPT"),
                      ("truncate", "RT_VV4L2_TRUNCATE"),
                      ("error", "RT_VV4L2_ERROR"),
                      ("drop", "RT_VV4L2_DROP")):
        frame_fault(tmp, base, name, var, report)
    fps_coerced(tmp, base, report)
    disk_full(tmp, report)
    for k, v in report.items():
        print("test_faults: %-8s %r" % (k, v))


if __name__ == "__main__":
    h.run(main, limit_s=150)
