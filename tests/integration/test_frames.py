"""test_frames.py: live takes that keep their raw frames (keep_frames).
The virtual camera replays fixtures/demo/ref.rtv (MJPEG) in real time and
a take records one pass of it with keep_frames: take.get and take.export
name its frames.rtv (a finished .rtv: header count, every record's CRC),
which holds exactly the frames of the take's samples. After a restart
without a camera the take is still there with its frames. The exported
file replayed through the virtual camera, recorded as a take with t = 0
at the same place, gives the live take's signal sample for sample (same
count, times within 10 us, values within 1e-2 of each column's scale),
and so does the offline analysis of the file (take.import); when the
live take lost frames to a busy machine, the camera replay is not
compared (the virtual camera does not replay sequence gaps). A live
take that lost frames (the camera's sequence gaps, RT_VV4L2_DROP) keeps
exactly the frames of its samples, and their offline analysis gives its
samples back, gaps included. The config's
[storage] keep_frames is the default of take.start. A YUYV camera keeps
its frames too. Then the disk fills while frames are written (files
capped at 2 MiB through RLIMIT_FSIZE: EFBIG; and a 1 MiB tmpfs as the
state directory when root may mount one: ENOSPC): the take stops at once,
is saved with its signals and without frames, marked interrupted with
frames_error; take.stop answers -32005 with data.take; nothing is left in
tmp/; the daemon keeps streaming and the next take saves normally. When
the cap is passed only by take.stop's last flush, take.stop answers
-32005 with the take, saved without frames."""

import os
import resource
import shutil
import struct
import subprocess
import time
import zlib

import harness as h
from retimed_client import StorageError

REF = os.path.join(h.DEMO, "ref.rtv")
REF_FRAMES = 174


def read_rtv(path):
    """(header dict, [(ts_us, seq, size)]) of a finished .rtv, checking
    every record's CRC and that the count matches."""
    with open(path, "rb") as f:
        data = f.read()
    h.check(data[:4] == b"RTV1", "%s: not an .rtv" % path)
    fmt, w, hh, num, den, count = struct.unpack_from("<IIIIIQ", data, 4)
    pos, recs = 32, []
    while pos < len(data):
        ts, seq, flags, size, crc = struct.unpack_from("<qIIII", data, pos)
        body = data[pos + 24:pos + 24 + size]
        h.check(len(body) == size and zlib.crc32(body) == crc,
                "%s: record %d damaged" % (path, len(recs)))
        recs.append((ts, seq, size))
        pos += 24 + size
    h.check(count == len(recs) and count > 0,
            "%s: header says %d frames, holds %d" % (path, count, len(recs)))
    return {"fmt": fmt, "width": w, "height": hh, "fps_num": num,
            "fps_den": den, "n_frames": count}, recs


def same_signals(a, b, what, t_shift=0.0):
    """a, b: take.get signals. t_shift: b's times minus a's."""
    h.check(len(a["t"]) == len(b["t"]),
            "%s: %d samples against %d" % (what, len(a["t"]), len(b["t"])))
    dt = max(abs(x + t_shift - y) for x, y in zip(a["t"], b["t"]))
    h.check(dt < 1e-5, "%s: times off by %.3g s" % (what, dt))
    for col in a["columns"]:
        x, y = a["columns"][col], b["columns"][col]
        scale = max(abs(v) for v in x) or 1
        dv = max(abs(p - q) for p, q in zip(x, y))
        h.check(dv <= 1e-2 * scale, "%s: column %s differs by %.3g (scale %.3g)"
                % (what, col, dv, scale))


def record_pass(c, d, frames, **kw):
    """One pass of the replay from its stream start, as harness.record,
    returning (TakeMeta, stream start)."""
    s = d.wait_stream(c)
    kw.setdefault("playback_start_us", s)
    take = c.take_start("reference", "kf", **kw)
    h.check(take["state"] == "recording", "take.start %r" % take)
    end_us = s + int(frames / h.FPS * 1e6) + 300000
    while h.now_us() < end_us:
        time.sleep(0.02)
    return c.take_stop(), s


def live_take(tmp):
    d = h.Daemon(tmp, source=REF).start()
    c = d.client()
    h.check("takes.frames" in c.server_info["capabilities"], "capabilities")
    take, _ = record_pass(c, d, REF_FRAMES, keep_frames=True)
    h.check(take["has_frames"] and take["state"] == "saved" and
            take["drops"]["frames"] == 0 and take["frames_error"] is None,
            "take %r" % take)
    got = c.take_get(take["id"], signals=True)
    fr = got["frames"]
    h.check(fr["path"] == os.path.join(d.state, "takes", take["id"],
                                        "frames.rtv"), "frames %r" % fr)
    hdr, recs = read_rtv(fr["path"])
    h.check(hdr["n_frames"] == take["n_frames"] == fr["n_frames"] and
            hdr["fmt"] == 0 and (hdr["fps_num"], hdr["fps_den"]) ==
            (60000, 1001) and fr["bytes"] == os.path.getsize(fr["path"]),
            "frames.rtv %r, take %r, take.get %r" % (hdr, take, fr))
    # The frames of the samples, no more: one more frame than samples
    # (the first pair's first), and the last sample ends on the last frame.
    h.check(len(recs) == take["n_samples"] + 1,
            "%d frames for %d samples" % (len(recs), take["n_samples"]))
    h.check(c.take_export(take["id"])["frames"]["path"] == fr["path"],
            "take.export names the frames")
    h.check(os.listdir(os.path.join(d.state, "tmp")) == [], "tmp/ not empty")
    h.check(d.stop() == 0, "exit status")
    return take, got["signals"], recs


def after_restart(tmp, take):
    d = h.Daemon(tmp, name="retimed-2").start()
    c = d.client()
    t = {x["id"]: x for x in c.take_list()}.get(take["id"])
    h.check(t and t["has_frames"] and t["n_frames"] == take["n_frames"],
            "after restart: %r" % t)
    path = c.take_get(take["id"])["frames"]["path"]
    out = os.path.join(tmp, "exported.rtv")
    shutil.copyfile(path, out)
    with open(d.log) as f:
        log = f.read()
    h.check("frames.rtv" not in log and "broken" not in log, log[-1500:])
    h.check(d.stop() == 0, "exit status")
    return out


def replayed(tmp, take, sig, recs, rtv):
    """The exported frames through the virtual camera: t = 0 where the
    live take had it relative to its first kept frame."""
    d = h.Daemon(os.path.join(tmp, "replay"), source=rtv,
                 name="retimed-replay")
    os.makedirs(d.tmp)
    d.start()
    c = d.client()
    s = d.wait_stream(c)
    t0 = s + (take["playback_start_us"] - recs[0][0])
    again, _ = record_pass(c, d, len(recs), playback_start_us=t0)
    b = c.take_get(again["id"], signals=True)["signals"]
    lost = take["drops"]["ring"] + take["drops"]["capture"]
    if lost:
        # The virtual camera shows the file's frames at its own period:
        # it does not replay a sequence gap (tests/vv4l2/README.md), so a
        # live take that lost frames to a busy machine cannot come back
        # time for time. The offline analysis below reads the frames'
        # own timestamps and is still compared exactly.
        print("live take lost %d frames (machine busy): the virtual "
              "camera's replay is not compared" % lost)
    else:
        same_signals(sig, b, "live take against its frames replayed")
    # Offline analysis of the same file: its t = 0 is its first frame.
    imp = c.take_import("offline", "reference", path=rtv)
    off = c.take_get(imp["id"], signals=True)["signals"]
    same_signals(sig, off, "live take against its frames analysed offline",
                 t_shift=off["t"][0] - sig["t"][0])
    h.check(d.stop() == 0, "exit status")


def lost_frames(tmp):
    """A live take that lost frames (sequence gaps from the camera, as a
    busy machine loses them to the ring): its frames.rtv holds exactly
    the frames its samples were made of, and their offline analysis gives
    the live samples back, gaps included."""
    d = h.Daemon(os.path.join(tmp, "lost"), source=REF,
                 env={"RT_VV4L2_DROP": "every:37"}, name="retimed-lost")
    os.makedirs(d.tmp)
    d.start()
    c = d.client()
    take, _ = record_pass(c, d, REF_FRAMES, keep_frames=True)
    h.check(take["drops"]["capture"] > 0 and take["has_frames"],
            "take lost no frame: %r" % take)
    got = c.take_get(take["id"], signals=True)
    _, recs = read_rtv(got["frames"]["path"])
    h.check(len(recs) == take["n_samples"] + 1,
            "lost frames: %d frames for %d samples" % (len(recs), take["n_samples"]))
    h.check(any(b[1] - a[1] > 1 for a, b in zip(recs, recs[1:])),
            "lost frames: no sequence gap in frames.rtv")
    imp = c.take_import("offline-lost", "reference", path=got["frames"]["path"])
    off = c.take_get(imp["id"], signals=True)["signals"]
    sig = got["signals"]
    same_signals(sig, off, "live take with lost frames against its frames "
                 "analysed offline", t_shift=off["t"][0] - sig["t"][0])
    h.check(d.stop() == 0, "exit status")


def config_default_and_yuyv(tmp):
    """[storage] keep_frames = yes makes it the default; a YUYV camera's
    frames are kept as YUYV."""
    yuyv = os.path.join(tmp, "yuyv.rtv")
    subprocess.run([os.path.join(h.BUILD, "tests", "test_vv4l2"),
                    "--write-fixture", yuyv, "yuyv"], check=True)
    d = h.Daemon(os.path.join(tmp, "yuyv"), source=yuyv, loop=1,
                 args=["--set", "storage.keep_frames=yes"], name="retimed-yuyv")
    os.makedirs(d.tmp)
    d.start()
    c = d.client()
    take, _ = record_pass(c, d, 30)
    h.check(take["has_frames"], "keep_frames = yes: %r" % take)
    hdr, recs = read_rtv(c.take_get(take["id"])["frames"]["path"])
    h.check(hdr["fmt"] == 1 and all(r[2] == 2 * hdr["width"] * hdr["height"]
                                    for r in recs), "YUYV frames %r" % hdr)
    no, _ = record_pass(c, d, 10, keep_frames=False)
    h.check(not no["has_frames"] and "frames" not in c.take_get(no["id"]),
            "keep_frames false: %r" % no)
    h.check(d.stop() == 0, "exit status")


def wait_event(c, method, pred, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        e = c.next_event(deadline - time.monotonic())
        if e and e.method == method and pred(e.params):
            return e.params
    raise h.Failure("no %s in %.0f s" % (method, timeout))


def frames_fail(d, errno_name):
    """The disk refuses the frames: the take stops, saved without them."""
    c = d.client()
    w = d.client()
    w.subscribe(["take"])
    d.wait_stream(c)
    take = c.take_start("new", "too big", keep_frames=True)
    cut = wait_event(w, "event.take", lambda p: p["state"] == "interrupted",
                     20)["take"]
    h.check(cut["id"] == take["id"] and cut["interrupted"] and
            not cut["has_frames"] and errno_name in (cut["frames_error"] or "")
            and cut["n_samples"] > 10, "interrupted take %r" % cut)
    e = h.expect_error(StorageError, c.take_stop)
    h.check(e.data.get("errno") == errno_name and
            e.data["take"]["id"] == take["id"] and "path" in e.data,
            "-32005 data %r" % e.data)
    listed = {t["id"]: t for t in c.take_list()}
    h.check(listed[take["id"]]["state"] == "interrupted", "listed %r" % listed)
    tdir = os.path.join(d.state, "takes", take["id"])
    h.check(sorted(os.listdir(tdir)) == ["meta.json", "signals.csv"] and
            os.listdir(os.path.join(d.state, "tmp")) == [],
            "on disk: %r" % os.listdir(tdir))
    h.check(c.status()["camera"]["state"] == "streaming", "camera")
    time.sleep(0.3)
    c.take_start("new", "small")
    time.sleep(0.6)
    ok = c.take_stop()
    h.check(ok["state"] == "saved" and not ok["has_frames"], "next %r" % ok)
    h.check(d.alive(), "retimed died")
    h.check(d.stop() == 0, "exit status")


def small_files():
    # Above the virtual camera's buffers (a memfd of 8 x 112 KiB).
    resource.setrlimit(resource.RLIMIT_FSIZE, (2 << 20, 2 << 20))


def efbig(tmp):
    d = h.Daemon(os.path.join(tmp, "efbig"), source=REF, loop=1,
                 preexec=small_files, name="retimed-efbig")
    os.makedirs(d.tmp)
    frames_fail(d.start(), "EFBIG")


def efbig_at_stop(tmp):
    """The file passes the cap only when take.stop flushes the rest (the
    writer buffers 1 MiB; 2 MiB of 13 KB frames is ~2.7 s, the next MiB
    ~4.1 s): take.stop answers -32005 with the take, saved without frames
    (not interrupted, as it ran to its stop)."""
    d = h.Daemon(os.path.join(tmp, "efbig2"), source=REF, loop=1,
                 preexec=small_files, name="retimed-efbig2")
    os.makedirs(d.tmp)
    c = d.start().client()
    d.wait_stream(c)
    take = c.take_start("new", "flushed too late", keep_frames=True)
    time.sleep(3.4)
    e = h.expect_error(StorageError, c.take_stop)
    t = e.data["take"]
    h.check(e.data.get("errno") == "EFBIG" and t["id"] == take["id"] and
            t["state"] in ("saved", "interrupted") and not t["has_frames"] and
            "EFBIG" in t["frames_error"], "-32005 data %r" % e.data)
    if t["interrupted"]:
        print("test_frames: the cap was reached before take.stop (a slow "
              "machine): the mid-take path again")
    h.check([x["id"] for x in c.take_list()] == [take["id"]], "listed")
    h.check(os.listdir(os.path.join(d.state, "tmp")) == [], "tmp/")
    h.check(d.stop() == 0, "exit status")


def enospc(tmp):
    base = os.path.join(tmp, "tmpfs")
    os.makedirs(base)
    mnt = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs",
                          base], stderr=subprocess.PIPE)
    if mnt.returncode != 0:
        print("test_frames: SKIPPING the ENOSPC case (cannot mount a tmpfs: "
              "%s); EFBIG covered it" % mnt.stderr.decode().strip())
        return
    d = h.Daemon(base, source=REF, loop=1, name="retimed-enospc")
    try:
        frames_fail(d.start(), "ENOSPC")
    finally:
        if d.alive():
            d.kill9()
        subprocess.run(["umount", base])


def main(tmp):
    take, sig, recs = live_take(tmp)
    rtv = after_restart(tmp, take)
    replayed(tmp, take, sig, recs, rtv)
    lost_frames(tmp)
    config_default_and_yuyv(tmp)
    efbig(tmp)
    efbig_at_stop(tmp)
    enospc(tmp)


if __name__ == "__main__":
    h.run(main, limit_s=180)
