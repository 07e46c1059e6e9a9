"""test_notify.py: the service manager's side without systemd: the test
is the manager. NOTIFY_SOCKET is a datagram socket it reads: READY=1 comes
once the socket answers, with a STATUS=; WATCHDOG_USEC asks for the
watchdog, fed while the capture side lives and no longer once the camera
stops delivering frames (a replay that ended, LOOP=0); SIGHUP gives
RELOADING=1 then READY=1; SIGTERM STOPPING=1. LISTEN_FDS/LISTEN_PID hand
the daemon a listening socket (socket activation): it serves on it, leaves
the path alone at exit, and without them binds its own."""

import os
import signal
import socket
import time

import harness as h


class Manager:
    def __init__(self, tmp):
        self.path = os.path.join(tmp, "notify")
        self.s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        self.s.bind(self.path)
        self.msgs = []

    def read(self, timeout):
        """Messages (each a dict) arriving within timeout seconds."""
        got = []
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return got
            self.s.settimeout(left)
            try:
                data = self.s.recv(4096).decode()
            except socket.timeout:
                return got
            msg = dict(kv.split("=", 1) for kv in data.split("\n") if "=" in kv)
            got.append(msg)
            self.msgs.append(msg)

    def wait_for(self, key, timeout):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for m in self.read(0.1):
                if key in m:
                    return m
        raise h.Failure("no %s in %.0f s (got %r)" % (key, timeout, self.msgs))


def notify_and_watchdog(tmp):
    m = Manager(tmp)
    d = h.Daemon(os.path.join(tmp, "n"), source=os.path.join(h.DEMO, "ref.rtv"),
                 loop=0, env={"NOTIFY_SOCKET": m.path,
                              "WATCHDOG_USEC": "300000"}, name="retimed-notify")
    os.makedirs(d.tmp)
    d.start(wait=False)
    ready = m.wait_for("READY", 20)
    h.check(ready.get("READY") == "1" and "camera streaming" in ready.get("STATUS", ""),
            "READY: %r" % ready)
    c = d.client()            # READY=1 came after the socket listens
    c.status()
    # Fed while frames come: a tick every 100 ms.
    t0 = time.monotonic()
    dogs = [x for x in m.read(1.0) if x.get("WATCHDOG") == "1"]
    h.check(len(dogs) >= 5, "%d WATCHDOG=1 in 1 s" % len(dogs))
    # The replay ends after 2.9 s; 5 s without a frame: no more feeding.
    start = d.wait_stream(c) / 1e6
    end = start + 174 / h.FPS
    quiet_from = end + 5.0 + 0.5
    while time.clock_gettime(time.CLOCK_MONOTONIC) < quiet_from:
        m.read(0.2)
    late = [x for x in m.read(1.5) if x.get("WATCHDOG") == "1"]
    h.check(not late, "the watchdog was fed %d times after the capture stalled" % len(late))
    with open(d.log) as f:
        h.check("not feeding the watchdog" in f.read(), "no log of the stall")
    d.proc.send_signal(signal.SIGHUP)
    m.wait_for("RELOADING", 5)
    h.check(m.wait_for("READY", 10)["READY"] == "1", "READY after reload")
    c.close()
    d.proc.send_signal(signal.SIGTERM)
    m.wait_for("STOPPING", 10)
    h.check(d.proc.wait(10) == 0, "exit status after SIGTERM")


def activation(tmp):
    base = os.path.join(tmp, "a")
    os.makedirs(base)
    path = os.path.join(base, "activated.sock")
    ls = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    ls.bind(path)
    ls.listen(8)
    d = h.Daemon(base, name="retimed-activated")
    fd = ls.fileno()
    # fd 3 with LISTEN_PID = the daemon's own pid: exec keeps the shell's.
    move = "" if fd == 3 else "exec 3<&%d %d<&-; " % (fd, fd)
    cmd = ["/bin/sh", "-c", move + 'LISTEN_FDS=1 LISTEN_PID=$$ exec "$@"',
           "sh"] + d.command()
    d.start(wait=False, pass_fds=(fd,), cmd=cmd)
    ls.close()
    d.sock = path
    d.wait_ready()
    c = d.client()
    h.check("takes" in c.server_info["capabilities"], "hello on the passed socket")
    h.check(not os.path.exists(os.path.join(base, "sock")),
            "the daemon bound its own socket besides the passed one")
    c.close()
    h.check(d.stop() == 0, "exit status")
    h.check(os.path.exists(path), "the activated socket's path was removed")
    # Without activation: its own socket, removed at exit.
    d2 = h.Daemon(base, name="retimed-plain").start()
    d2.client().close()
    h.check(d2.stop() == 0, "exit status")
    h.check(not os.path.exists(d2.sock), "own socket left behind")
    # A second daemon on a live socket refuses to start.
    d3 = h.Daemon(base, name="retimed-one").start()
    d4 = h.Daemon(base, name="retimed-two").start(wait=False)
    h.check(d4.proc.wait(20) == 1, "a second daemon on a live socket started")
    d3.client().status()
    d3.stop()


def main(tmp):
    notify_and_watchdog(tmp)
    activation(tmp)


if __name__ == "__main__":
    h.run(main, limit_s=90)
