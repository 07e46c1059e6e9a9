"""test_valgrind.py: the daemon under valgrind memcheck through a whole
session (issue 5): record a reference and a new take through the virtual
camera, correspond, retime, take methods, malformed lines, SIGTERM; then a
restart on the same state: the takes listed, the same correspondence. Both
runs must end with no memcheck error (invalid read/write, uninitialised
value used in a branch, invalid free) and nothing definitely or indirectly
lost. Under memcheck the analysis runs ~50x slower than the camera, so the
takes have ring drops: this test is about memory, not signal fidelity.

libhwy (loaded through OpenCV's videoio -> libavcodec -> libjxl) runs
rdtscp in a static initializer, and valgrind 3.19 refuses rdtscp on a CPU
whose cpuid does not list it (this machine's): the test preloads a
one-function library (vg_hwy.c, built here into the temporary directory)
that answers hwy::platform::TimerResolution() instead. Only Highway's own
benchmark timer is replaced; nothing of ours.

Env: RT_VALGRIND (default "valgrind"); skipped with a message when it is
not installed. ~60-120 s."""

import json
import os
import re
import shutil
import subprocess
import sys
import time

import harness as h
from retimed_client import NoImpulses  # noqa: E402  (harness sets the path)

MEMCHECK = ["--tool=memcheck", "--error-exitcode=99", "--leak-check=full",
            "--show-leak-kinds=definite,indirect",
            "--errors-for-leak-kinds=definite,indirect",
            "--num-callers=30", "--child-silent-after-fork=yes"]


def hwy_shim(tmp):
    out = os.path.join(tmp, "vg_hwy.so")
    src = os.path.join(os.path.dirname(os.path.abspath(__file__)),
                       "vg_hwy.c")
    subprocess.run(["cc", "-shared", "-fPIC", "-O1", "-o", out, src],
                   check=True)
    return out


class VgDaemon(h.Daemon):
    shim = None

    def environment(self):
        env = super().environment()
        pre = env.get("LD_PRELOAD")
        env["LD_PRELOAD"] = self.shim + (":" + pre if pre else "")
        return env

    def command(self):
        vg = os.environ.get("RT_VALGRIND", "valgrind")
        return [vg, "--log-file=%s.vg" % self.log] + MEMCHECK + \
            super().command()


def vg_report(d):
    with open(d.log + ".vg") as f:
        return f.read()


def check_clean(d, code, what):
    rep = vg_report(d)
    errs = re.findall(r"ERROR SUMMARY: (\d+) errors", rep)
    lost = re.findall(r"(definitely|indirectly) lost: ([\d,]+) bytes", rep)
    if code != 0 or not errs or int(errs[-1]) != 0 or \
            any(n != "0" for _, n in lost):
        sys.stderr.write(rep[-20000:])
        raise h.Failure("%s: exit %s, %s errors, lost %r" %
                        (what, code, errs[-1] if errs else "?", lost))
    possibly = re.findall(r"possibly lost: ([\d,]+) bytes", rep)
    print("%s: exit 0, ERROR SUMMARY 0, definitely/indirectly lost %s, "
          "possibly lost %s" % (what, [n for _, n in lost], possibly))


def record(c, d, role, name, seconds):
    s = d.wait_stream(c, timeout=60)
    take = c.take_start(role, name, playback_start_us=s)
    h.check(take["state"] == "recording", "take.start: %r" % take)
    time.sleep(seconds)
    t = c.take_stop()
    print("%s take: %d samples" % (role, t["n_samples"]))
    h.check(t["state"] == "saved" and t["n_samples"] > 0,
            "%s take: %r" % (role, t))
    return t


def malformed(d):
    s = h.raw_socket(d.sock)
    for line in (b"{", b"[]", b'{"jsonrpc":"2.0","id":1,"method":7}',
                 b'{"jsonrpc":"2.0","id":2,"method":"no.such"}',
                 b'{"jsonrpc":"2.0","id":3,"method":"take.get",'
                 b'"params":{"id":"../x"}}'):
        s.sendall(line + b"\n")
        reply = json.loads(h.read_line(s))
        h.check("error" in reply, "%r: %r" % (line, reply))
    s.close()


def correspond(c, ref, new):
    """The correspondence, or "no impulses" when the daemon refuses
    (-32004): under valgrind the camera drops most frames, and the takes
    may hold no impulse pair at all; either answer must be valgrind-clean
    and the same across a restart."""
    try:
        return c.correspond(ref["id"], new["id"], column="s_vy")
    except NoImpulses:
        return "no impulses"


def first_run(tmp, curves):
    d = VgDaemon(tmp, source=os.path.join(h.DEMO, "ref.rtv"), loop=1)
    d.start(wait=False)
    d.wait_ready(timeout=120)
    c = d.client(timeout=300)
    c.hello()
    ref = record(c, d, "reference", "ref", 3)
    new = record(c, d, "new", "new", 3)
    corr = correspond(c, ref, new)
    try:
        c.retime(ref["id"], new["id"], curves, column="s_vy")
    except NoImpulses:
        pass  # the same refusal as correspond's, as valgrind-clean
    c.take_rename(new["id"], "new renamed")
    c.take_get(ref["id"], signals=True)
    c.take_export(ref["id"])
    c.take_delete(c.take_import("csv", "new", csv="t,s\n0,1\n0.1,2\n0.2,1\n")
                  ["id"])
    malformed(d)
    c.status()
    c.close()
    check_clean(d, d.stop(timeout=300), "first run")
    return ref, new, corr


def second_run(tmp, ref, new, corr):
    d = VgDaemon(tmp, name="retimed2")
    d.start(wait=False)
    d.wait_ready(timeout=120)
    c = d.client(timeout=300)
    ids = sorted(t["id"] for t in c.take_list())
    h.check(ids == sorted([ref["id"], new["id"]]), "after restart %r" % ids)
    again = correspond(c, ref, new)
    h.check(again == corr, "correspondence changed across the restart")
    c.close()
    check_clean(d, d.stop(timeout=300), "second run")


def main(tmp):
    VgDaemon.shim = hwy_shim(tmp)
    with open(os.path.join(h.BALL, "curves.json")) as f:
        curves = json.load(f)
    ref, new, corr = first_run(tmp, curves)
    second_run(tmp, ref, new, corr)


if __name__ == "__main__":
    if not shutil.which(os.environ.get("RT_VALGRIND", "valgrind")):
        print("test_valgrind.py: SKIP: valgrind is not installed")
        sys.exit(0)
    h.run(main, limit_s=600)
