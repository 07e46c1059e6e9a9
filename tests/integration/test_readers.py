"""test_readers.py: the daemon's readers make progress or fail (issue 14,
docs/reliability.md "Readers"). take.import by path of a FIFO (.csv,
.rtv, a video name) and of a directory is refused at once with -32006
naming params.path (a FIFO used to block the compute thread in open(2)
for ever); a .rtv with a flipped byte (CRC mismatch), a zeroed frame size
and one cut in half (header count above what is there) are imported
from what they hold, in bounded time; after each a small correspond is
answered, so the one compute thread was not wedged; the daemon stops on
SIGTERM with exit 0. Prints the time of each."""

import os
import struct
import time

import harness as h

REF = os.path.join(h.DEMO, "ref.rtv")
SIG5 = {"t": [0, 1, 2, 3, 4], "s": [0, 1, 0, 1, 0]}
LIMIT_S = 10      # any one call; each takes well under a second


def damaged_takes(tmp):
    """flip.rtv, size0.rtv, cut.rtv from the demo take (174 frames)."""
    b = open(REF, "rb").read()
    recs, pos = [], 32
    while pos + 24 <= len(b):
        recs.append(pos)
        pos += 24 + struct.unpack_from("<I", b, pos + 16)[0]
    h.check(len(recs) == 174, "the demo take has %d records" % len(recs))
    out = {}
    flip = bytearray(b)
    flip[recs[10] + 24 + 100] ^= 0xFF
    zero = bytearray(b)
    struct.pack_into("<I", zero, recs[20] + 16, 0)
    for name, data in (("flip", flip), ("size0", zero),
                       ("cut", b[:recs[87]])):
        out[name] = os.path.join(tmp, name + ".rtv")
        with open(out[name], "wb") as f:
            f.write(data)
    return out


def timed(what, fn, *args, **kw):
    t0 = time.monotonic()
    r = fn(*args, **kw)
    dt = time.monotonic() - t0
    h.check(dt < LIMIT_S, "%s took %.1f s" % (what, dt))
    return r, dt


def refused(c, path, text):
    e, dt = timed("import " + path, h.expect_error,
                  h.retimed_client.RetimedError, c.take_import, "x", "new",
                  path=path)
    h.check(e.code == -32006 and text in str(e),
            "import %s: %r, expected -32006 '%s'" % (path, e, text))
    h.check((e.data or {}).get("where") == "params.path",
            "import %s: data %r" % (path, e.data))
    return dt


def answered(c, after):
    """The compute thread is free: a small correspond is answered (five
    samples hold no impulse: the answer is -32004, promptly)."""
    e, dt = timed("correspond after " + after, h.expect_error,
                  h.retimed_client.NoImpulses, c.correspond, SIG5, SIG5)
    h.check(e.code == -32004, "correspond: %r" % e)
    return dt


def main(tmp):
    d = h.Daemon(tmp).start()
    c = d.client(timeout=LIMIT_S * 2)
    figures = []
    for name in ("fifo.csv", "fifo.rtv", "fifo.mp4"):
        p = os.path.join(tmp, name)
        os.mkfifo(p)
        figures.append((name, refused(c, p, "not a regular file")))
        figures.append(("correspond", answered(c, name)))
    p = os.path.join(tmp, "dir.csv")
    os.mkdir(p)
    figures.append(("dir.csv", refused(c, p, "directory")))
    for name, p in damaged_takes(tmp).items():
        r, dt = timed("import " + name, c.take_import, name, "new", path=p)
        n = r.get("take", r)["n_samples"]
        want = 86 if name == "cut" else 172
        h.check(abs(n - want) <= 2, "%s: %d samples, expected ~%d" %
                (name, n, want))
        figures.append((name + ".rtv (%d samples)" % n, dt))
        figures.append(("correspond", answered(c, name)))
    c.close()
    t0 = time.monotonic()
    h.check(d.stop() == 0, "retimed did not exit 0 on SIGTERM")
    figures.append(("SIGTERM to exit", time.monotonic() - t0))
    print("test_readers: " + "; ".join("%s %.0f ms" % (w, s * 1000)
                                       for w, s in figures))


if __name__ == "__main__":
    h.run(main, limit_s=120)
