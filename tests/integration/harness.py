"""harness.py: what the integration tests share: the real daemon started
on a temporary socket and state directory, with the virtual V4L2 camera
(build/libvv4l2.so, LD_PRELOADed) replaying a recorded take, the Python
client (client/python/retimed_client) and retimectl (the C client).

Env: RT_BUILD (build dir, default build). Run from the repo root.
Each test is a script: main() runs under a time limit; any failure raises
and the script exits 1 after printing the daemon's log."""

import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import traceback

ROOT = os.getcwd()
BUILD = os.path.abspath(os.environ.get("RT_BUILD", "build"))
RETIMED = os.path.join(BUILD, "retimed")
RETIMECTL = os.path.join(BUILD, "retimectl")
VV4L2 = os.path.join(BUILD, "libvv4l2.so")
DEMO = os.path.join(ROOT, "fixtures", "demo")
BALL = os.path.join(ROOT, "fixtures", "bouncing_ball_retiming")
FPS = 60000 / 1001

sys.path.insert(0, os.path.join(ROOT, "client", "python"))
import retimed_client  # noqa: E402  (the path above)
from retimed_client import Client  # noqa: E402

_daemons = []


class Failure(Exception):
    pass


def check(cond, what):
    if not cond:
        raise Failure(what)


def expect_error(cls, fn, *args, **kw):
    """fn(*args) must raise cls (a retimed_client error); returns it."""
    try:
        fn(*args, **kw)
    except cls as e:
        return e
    except retimed_client.RetimedError as e:
        raise Failure("%s: expected %s, got %r" % (fn, cls.__name__, e))
    raise Failure("%s: expected %s, got success" % (fn, cls.__name__))


def now_us():
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC) // 1000


class Daemon:
    """retimed on tmp/sock with state in tmp/state. source: an .rtv the
    virtual camera replays (None: no camera, -d none)."""

    def __init__(self, tmp, source=None, loop=0, args=(), env=None,
                 preexec=None, name="retimed"):
        self.tmp = tmp
        self.sock = os.path.join(tmp, "sock")
        self.state = os.path.join(tmp, "state")
        self.source = source
        self.loop = loop
        self.args = list(args)
        self.env = dict(env or {})
        self.preexec = preexec
        self.log = os.path.join(tmp, name + ".log")
        self.proc = None

    def command(self):
        cmd = [RETIMED, "-s", self.state, "-S", self.sock, "--config",
               os.devnull]
        if self.source is None:
            cmd += ["-d", "none"]
        return cmd + self.args

    def environment(self):
        env = dict(os.environ)
        for k in ("NOTIFY_SOCKET", "LISTEN_FDS", "LISTEN_PID",
                  "LISTEN_FDNAMES", "WATCHDOG_USEC", "WATCHDOG_PID"):
            env.pop(k, None)
        if self.source is not None:
            check(os.path.exists(VV4L2), "no %s: build it (make)" % VV4L2)
            env.update(LD_PRELOAD=VV4L2, RT_VV4L2_SOURCE=self.source,
                       RT_VV4L2_LOOP=str(self.loop))
        env.update(self.env)
        return env

    def start(self, wait=True, pass_fds=(), cmd=None):
        check(os.access(RETIMED, os.X_OK), "no %s: build it (make)" % RETIMED)
        with open(self.log, "ab") as log:
            self.proc = subprocess.Popen(
                cmd or self.command(), stdout=log, stderr=log,
                stdin=subprocess.DEVNULL, env=self.environment(),
                pass_fds=pass_fds, preexec_fn=self.preexec)
        _daemons.append(self)
        if wait:
            self.wait_ready()
        return self

    def wait_ready(self, timeout=20):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            check(self.proc.poll() is None,
                  "retimed exited with %s at start" % self.proc.returncode)
            try:
                c = Client(self.sock, timeout=5)
                c.close()
                return
            except retimed_client.ConnectionClosed:
                time.sleep(0.05)
        raise Failure("retimed did not answer on %s in %d s" %
                      (self.sock, timeout))

    def client(self, **kw):
        kw.setdefault("timeout", 60)
        return Client(self.sock, **kw)

    def alive(self):
        return self.proc is not None and self.proc.poll() is None

    def stop(self, sig=signal.SIGTERM, timeout=30):
        if not self.alive():
            return self.proc.returncode if self.proc else None
        self.proc.send_signal(sig)
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            raise Failure("retimed did not stop in %d s after %s" %
                          (timeout, sig))

    def kill9(self):
        self.proc.kill()
        self.proc.wait()

    def wait_stream(self, c, timeout=10):
        """The camera's stream start (CLOCK_MONOTONIC us), once known."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            cam = c.status()["camera"]
            if cam.get("stream_start_us"):
                return cam["stream_start_us"]
            time.sleep(0.02)
        raise Failure("the camera never streamed")


def ctl(*args, sock=None, code=0, stdin=None):
    """Runs retimectl (the C client); returns stdout. code: the exit
    status it must have."""
    env = dict(os.environ)
    if sock:
        env["RETIMED_SOCKET"] = sock
    p = subprocess.run([RETIMECTL] + list(args), env=env, input=stdin,
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       timeout=120)
    if p.returncode != code:
        raise Failure("retimectl %s: exit %d, expected %d\n%s%s" % (
            " ".join(args), p.returncode, code, p.stdout.decode(),
            p.stderr.decode()))
    return p.stdout.decode()


def ctl_json(*args, sock=None):
    return json.loads(ctl(*args, "--json", sock=sock))


def record(c, d, role, name, source_frames, **kw):
    """Records one pass of the replayed take with t = 0 at its first
    frame (the stream start): the Python client's way."""
    s = d.wait_stream(c)
    take = c.take_start(role, name, playback_start_us=s, **kw)
    check(take["state"] == "recording", "take.start: %r" % take)
    end_us = s + int(source_frames / FPS * 1e6) + 250000
    while now_us() < end_us:
        time.sleep(0.02)
    return c.take_stop()


def raw_socket(path):
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.connect(path)
    s.settimeout(10)
    return s


def read_line(s, buf=None):
    """One line from a raw socket (b"" at EOF); buf: leftover bytes list."""
    buf = buf if buf is not None else [b""]
    while b"\n" not in buf[0]:
        chunk = s.recv(65536)
        if not chunk:
            return b""
        buf[0] += chunk
    line, buf[0] = buf[0].split(b"\n", 1)
    return line


def rpc(s, obj_or_text, buf=None):
    """Sends one request line on a raw socket and reads one reply."""
    data = obj_or_text if isinstance(obj_or_text, bytes) else \
        (obj_or_text if isinstance(obj_or_text, str) else
         json.dumps(obj_or_text)).encode()
    s.sendall(data + b"\n")
    line = read_line(s, buf)
    check(line, "connection closed after %r" % data[:80])
    return json.loads(line)


def run(main, limit_s=240):
    """Runs main(tmp) with a time limit; exit status 0 or 1."""
    tmp = tempfile.mkdtemp(prefix="rt-it-")

    def on_alarm(*_):
        raise Failure("time limit (%d s) reached" % limit_s)

    signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(limit_s)
    name = os.path.basename(sys.argv[0])
    t0 = time.monotonic()
    ok = False
    try:
        main(tmp)
        ok = True
    except Exception:
        traceback.print_exc()
    finally:
        signal.alarm(0)
        for d in _daemons:
            if d.alive():
                d.proc.kill()
                d.proc.wait()
    if not ok:
        for d in _daemons:
            if os.path.exists(d.log):
                sys.stderr.write("---- %s ----\n" % d.log)
                with open(d.log, errors="replace") as f:
                    sys.stderr.write(f.read()[-6000:])
    else:
        subprocess.run(["rm", "-rf", tmp])
    print("%s: %s in %.1f s" % (name, "ok" if ok else "FAILED",
                                time.monotonic() - t0))
    sys.exit(0 if ok else 1)


def first_reply(s):
    """The first reply line a raw socket got before it closed (parsed), or
    None; for the kill -9 tests: was the request acknowledged?"""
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
    return json.loads(buf.split(b"\n", 1)[0])


class Watcher:
    """Another client calling status all along: it must keep answering
    within 1 s, whatever the client under test does. done() checks it
    got more than min_calls answers; returns (calls, worst seconds)."""

    def __init__(self, d, min_calls=10):
        self.c = d.client(timeout=5)
        self.min_calls = min_calls
        self.worst, self.calls, self.error, self.stop = 0.0, 0, None, False
        self.t = threading.Thread(target=self.loop, daemon=True)
        self.t.start()

    def loop(self):
        try:
            while not self.stop:
                t0 = time.monotonic()
                self.c.status()
                self.worst = max(self.worst, time.monotonic() - t0)
                self.calls += 1
                time.sleep(0.01)
        except Exception as e:  # reported by done()
            self.error = e

    def done(self):
        self.stop = True
        self.t.join(10)
        check(self.error is None, "the other client failed: %r" % self.error)
        check(self.calls > self.min_calls,
              "the other client got %d answers" % self.calls)
        check(self.worst < 1.0, "the other client waited %.2f s" % self.worst)
        return self.calls, self.worst
