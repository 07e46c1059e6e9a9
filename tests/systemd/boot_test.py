#!/usr/bin/env python3
"""boot_test.py: retimed's units under a real systemd as PID 1.

Boots this machine's own /usr in a throw-away container (systemd-nspawn
--volatile=yes: a tmpfs root, so every library the daemon links is there
and nothing the boot writes survives), with the build installed by
`make install DESTDIR=` bound over /usr/local, the virtual camera
(tests/vv4l2) preloaded through a test-only drop-in, and checks what the
units, retimed(8) and docs/reliability.md promise, each as its own case:

  sysusers, tmpfiles        the retimed user and group, directory modes
  socket-activation         only retimed.socket started; the first client
                            starts the service; active only after READY=1;
                            STATUS= in `systemctl status`
  session, refused          record/correspond/retime as a member of group
                            retimed under the full hardening; a user
                            outside the group is refused by the socket mode
  owners                    the daemon sees each client's own uid: another
                            member of the group cannot remove the take
  watchdog                  SIGSTOP: killed and restarted within
                            WatchdogSec + margin, takes still there
  reload, stop              config reread on reload; a recording take
                            saved at stop
  security                  the running unit's exposure = the offline one
  user-unit                 the user units under `systemd --user`
                            (user@.service of a test user)

The host need not run systemd: the container is started and stopped by
its PID (no machinectl), commands run inside with nsenter. Every wait is
bounded; the container is killed on any exit. Where it cannot start (no
nspawn, not root, no namespaces) the test says SKIP and why, exit 77.
On a failure the container's journal and the daemon's log are kept in
OUT (default build/check-systemd/).

Usage: boot_test.py [--build DIR] [--out DIR] [--keep]
Exit: 0 all passed, 1 a case failed, 77 skipped.
"""
import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TEST_DIR = "/usr/local/lib/retimed-test"   # inside the container
WATCHDOG_S = 10.0                           # WatchdogSec= of retimed.service
FPS = 59.94005994005994


class Skip(Exception):
    pass


def log(msg):
    print(msg, flush=True)


def run(cmd, timeout=60, check=True, **kw):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       text=True, timeout=timeout, **kw)
    if check and p.returncode != 0:
        raise RuntimeError("%s: exit %d: %s%s" % (" ".join(cmd), p.returncode,
                                                 p.stdout, p.stderr))
    return p


class Container:
    """A booted systemd-nspawn container, commands run in it by nsenter."""

    def __init__(self, out, binds, name):
        self.out = out
        self.binds = binds
        self.name = name
        self.proc = None
        self.pid1 = None
        self.boot_s = None
        self.ids = {}

    def start(self, timeout=60):
        cmd = ["systemd-nspawn", "--quiet", "--register=no", "--keep-unit",
               "-D", "/", "--volatile=yes", "--private-network",
               "--machine=" + self.name, "--timezone=off",
               "--resolv-conf=off", "--link-journal=no",
               "--console=read-only"]
        cmd += ["--bind-ro=%s:%s" % b if ro else "--bind=%s:%s" % b
                for b, ro in self.binds]
        # Firstboot would prompt on the console for locale, timezone and
        # root password: the container's PID 1 takes its argv as the
        # kernel command line.
        cmd += ["-b", "--", "systemd.firstboot=off"]
        self.bootlog = open(os.path.join(self.out, "nspawn.log"), "w")
        t0 = time.monotonic()
        self.proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL,
                                     stdout=self.bootlog,
                                     stderr=subprocess.STDOUT,
                                     start_new_session=True)
        deadline = t0 + timeout
        # The container's systemd is the nspawn process's only child.
        while time.monotonic() < deadline and self.pid1 is None:
            if self.proc.poll() is not None:
                raise Skip("systemd-nspawn exited %d before booting (%s)"
                           % (self.proc.returncode, self.tail()))
            for kid in self.children(self.proc.pid):
                try:
                    with open("/proc/%d/comm" % kid) as f:
                        if f.read().strip() == "systemd":
                            self.pid1 = kid
                except OSError:
                    pass
            time.sleep(0.05)
        if self.pid1 is None:
            raise Skip("no systemd in the container after %d s (%s)"
                       % (timeout, self.tail()))
        state = ""
        while time.monotonic() < deadline:
            p = self.sh(["systemctl", "is-system-running"], check=False,
                        timeout=10)
            state = p.stdout.strip()
            if state in ("running", "degraded"):
                break
            time.sleep(0.1)
        else:
            raise Skip("container not booted after %d s: %r (%s)"
                       % (timeout, state, self.tail()))
        self.boot_s = time.monotonic() - t0
        return state

    @staticmethod
    def children(pid):
        kids = []
        try:
            for task in os.listdir("/proc/%d/task" % pid):
                with open("/proc/%d/task/%s/children" % (pid, task)) as f:
                    kids += [int(x) for x in f.read().split()]
        except OSError:
            pass
        return kids

    def tail(self):
        try:
            with open(os.path.join(self.out, "nspawn.log")) as f:
                return " | ".join(f.read().strip().splitlines()[-3:])
        except OSError:
            return ""

    def sh(self, args, user=None, timeout=30, check=True, env=None, **kw):
        """Runs args in the container, as root or as user (setpriv: no PAM,
        the user's groups from the container's /etc/group)."""
        e = ["env", "-i", "PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin"]
        if user:
            e = self.as_user(user) + e + ["HOME=" + self.ids[user][2],
                                          "USER=" + user]
        e += ["%s=%s" % kv for kv in (env or {}).items()]
        return run(["nsenter", "-t", str(self.pid1), "-a"] + e + list(args),
                   timeout=timeout, check=check, **kw)

    def as_user(self, user):
        if user not in self.ids:
            pw = self.sh(["getent", "passwd", user]).stdout.strip().split(":")
            self.ids[user] = (pw[2], pw[3], pw[5])
        uid, gid = self.ids[user][:2]
        return ["setpriv", "--reuid=" + uid, "--regid=" + gid,
                "--init-groups", "--"]

    def enter(self, user=None):
        """The command prefix to run something in the container."""
        return (["nsenter", "-t", str(self.pid1), "-a"] +
                (self.as_user(user) if user else []))

    def stop(self, timeout=20):
        if not self.proc or self.proc.poll() is not None:
            return
        # SIGTERM makes nspawn ask PID 1 to power off; past the timeout
        # killing PID 1 ends its pid namespace, and nspawn exits.
        self.proc.terminate()
        try:
            self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            if self.pid1:
                try:
                    os.kill(self.pid1, signal.SIGKILL)
                except OSError:
                    pass
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except OSError:
                pass
            self.proc.wait(10)


class Test:
    def __init__(self, args):
        self.args = args
        self.out = os.path.abspath(args.out)
        self.build = os.path.abspath(args.build)
        self.passed, self.failed = [], []
        self.figures = []
        self.c = None

    # ---- helpers inside the container ----
    def ctl(self, *args, user="rtuser", timeout=60, check=True, env=None):
        return self.c.sh(["retimectl"] + list(args), user=user,
                         timeout=timeout, check=check, env=env)

    def show(self, unit, *props):
        args = ["systemctl", "show", unit, "--property=" + ",".join(props)]
        p = self.c.sh(args)
        return dict(l.split("=", 1) for l in p.stdout.splitlines() if "=" in l)

    def wait_for(self, what, fn, timeout, step=0.1):
        deadline = time.monotonic() + timeout
        while True:
            v = fn()
            if v:
                return v
            if time.monotonic() > deadline:
                raise AssertionError("timed out after %.0f s waiting for %s"
                                     % (timeout, what))
            time.sleep(step)

    def status(self, user="rtuser"):
        p = self.ctl("status", "--json", user=user, check=False, timeout=15)
        if p.returncode != 0:
            return None
        return json.loads(p.stdout)

    def takes(self):
        p = self.ctl("takes", "--json")
        v = json.loads(p.stdout)
        v = v.get("takes", v) if isinstance(v, dict) else v
        return [t["id"] for t in v]

    def set_source(self, rtv):
        with open(os.path.join(self.etc, "test.env"), "w") as f:
            f.write("RT_VV4L2_SOURCE=%s/%s\n" % (TEST_DIR, rtv))

    def main_pid(self):
        return int(self.show("retimed.service", "MainPID")["MainPID"])

    def journal(self, *args):
        return self.c.sh(["journalctl", "--no-pager", "-o", "short-monotonic"]
                         + list(args), check=False, timeout=30).stdout

    # ---- set-up ----
    def install(self):
        root = os.path.join(self.out, "root")
        shutil.rmtree(root, ignore_errors=True)
        run(["make", "--no-print-directory", "-C", REPO, "install",
             "BUILD=" + self.build, "DESTDIR=" + root, "PREFIX=/usr/local"],
            timeout=600)
        test = root + TEST_DIR
        os.makedirs(test)
        shutil.copy(os.path.join(self.build, "libvv4l2.so"), test)
        for f in ("fixtures/demo/ref.rtv", "fixtures/demo/new.rtv",
                  "fixtures/demo/ref.json", "fixtures/demo/new.json",
                  "fixtures/bouncing_ball_retiming/curves.json"):
            shutil.copy(os.path.join(REPO, f), test)
        # The installed configuration, bound writable at /etc/retimed so
        # that the reload case can edit it from here.
        self.etc = os.path.join(self.out, "etc-retimed")
        shutil.rmtree(self.etc, ignore_errors=True)
        shutil.copytree(os.path.join(root, "etc/retimed"), self.etc)
        self.conf = os.path.join(self.etc, "retimed.conf")
        self.set_source("ref.rtv")
        # The test-only drop-in: the virtual camera, from a path the
        # hardened unit can read (/usr/local: ProtectSystem=strict keeps it
        # read-only, which is all it needs).
        dropin = os.path.join(self.out, "dropin")
        shutil.rmtree(dropin, ignore_errors=True)
        os.makedirs(dropin)
        with open(os.path.join(dropin, "test.conf"), "w") as f:
            f.write("# check-systemd only: the virtual camera (tests/vv4l2).\n"
                    "[Service]\n"
                    "Environment=LD_PRELOAD=%s/libvv4l2.so\n"
                    "EnvironmentFile=/etc/retimed/test.env\n" % TEST_DIR)
        # First boot with an empty /etc applies the presets, Debian's
        # "enable *": retimed would start at boot, before the cases look
        # at what tmpfiles and the socket alone do, and so would whatever
        # else this machine has installed (a database, docker). What the
        # cases need (journald, dbus, logind, user@) is static.
        preset = os.path.join(self.out, "00-retimed-check.preset")
        with open(preset, "w") as f:
            f.write("disable *\n")
        for d in (root, self.etc, dropin):
            os.chmod(d, 0o755)
        return [((root + "/usr/local", "/usr/local"), True),
                ((self.etc, "/etc/retimed"), False),
                ((dropin, "/etc/systemd/system/retimed.service.d"), True),
                ((preset, "/etc/systemd/system-preset/00-retimed-check.preset"), True),
                # Debian's BLAS/LAPACK (under OpenCV) are /etc/alternatives
                # links; user@.service needs PAM's configuration.
                (("/etc/alternatives", "/etc/alternatives"), True),
                (("/etc/pam.d", "/etc/pam.d"), True),
                (("/etc/security", "/etc/security"), True)]

    # ---- the cases ----
    def case_sysusers(self):
        pw = self.c.sh(["getent", "passwd", "retimed"]).stdout.strip().split(":")
        gr = self.c.sh(["getent", "group", "retimed"]).stdout.strip().split(":")
        assert pw[0] == "retimed" and gr[0] == "retimed", (pw, gr)
        assert pw[3] == gr[2], "primary group %s, not retimed's %s" % (pw[3], gr[2])
        assert pw[5] == "/var/lib/retimed", "home %s" % pw[5]
        assert int(pw[2]) < 1000, "uid %s is not a system uid" % pw[2]
        video = self.c.sh(["getent", "group", "video"]).stdout.strip().split(":")
        assert "retimed" in video[3].split(","), "not in group video: %s" % video
        return "uid %s gid %s, in video" % (pw[2], gr[2])

    def stat(self, path):
        return self.c.sh(["stat", "-c", "%a %U %G", path]).stdout.split()

    def case_tmpfiles(self):
        # Before the service ever ran: what systemd-tmpfiles-setup made.
        want = {"/var/lib/retimed": ["750", "retimed", "retimed"],
                "/run/retimed": ["755", "root", "retimed"]}
        for path, w in want.items():
            got = self.stat(path)
            assert got == w, "%s: %s, want %s" % (path, got, w)
        return ", ".join("%s %s" % (p, " ".join(w)) for p, w in want.items())

    def case_socket_activation(self):
        a = self.show("retimed.service", "ActiveState")["ActiveState"]
        assert a == "inactive", "retimed.service %s before the socket" % a
        self.c.sh(["systemctl", "start", "retimed.socket"])
        assert self.stat("/run/retimed/retimed.sock") == ["660", "root", "retimed"], \
            self.stat("/run/retimed/retimed.sock")
        a = self.show("retimed.service", "ActiveState")["ActiveState"]
        assert a == "inactive", "retimed.service %s with only the socket" % a
        # PID 1 at debug level logs each notification it gets, to see that
        # the unit went active on READY=1.
        self.c.sh(["systemd-analyze", "log-level", "debug"])
        t0 = time.monotonic()
        st = self.wait_for("retimectl status", lambda: self.status(), 30)
        first_s = time.monotonic() - t0
        self.c.sh(["systemd-analyze", "log-level", "info"])
        p = self.show("retimed.service", "ActiveState", "SubState", "Type",
                      "StatusText", "MainPID", "NRestarts",
                      "ExecMainStartTimestampMonotonic",
                      "ActiveEnterTimestampMonotonic")
        assert p["Type"] == "notify" and p["ActiveState"] == "active", p
        assert p["StatusText"], "no STATUS= (StatusText empty)"
        j = self.journal("_PID=1", "-u", "retimed.service")
        ready = [l for l in j.splitlines() if "Got notification message" in l
                 and "READY=1" in l]
        assert ready, "PID 1 logged no READY=1 from retimed"
        started = [l for l in j.splitlines() if "Started retimed.service" in l
                   or "Started retimed" in l]
        assert started, "no 'Started' line"
        jl = j.splitlines()
        assert jl.index(ready[0]) < jl.index(started[-1]), \
            "active before READY=1:\n" + j
        st_out = self.c.sh(["systemctl", "status", "--no-pager", "--full",
                            "retimed.service"], check=False).stdout
        assert 'Status: "%s"' % p["StatusText"] in st_out, st_out
        ready_ms = (int(p["ActiveEnterTimestampMonotonic"]) -
                    int(p["ExecMainStartTimestampMonotonic"])) / 1000
        self.figures.append("first client to answer %.2f s, exec to READY=1 %.0f ms"
                            % (first_s, ready_ms))
        return "first status %.2f s, exec->active %.0f ms, STATUS=%r; camera %s" % (
            first_s, ready_ms, p["StatusText"], st["camera"].get("state"))

    def record(self, role, rtv):
        """A take of one pass of rtv, t = 0 at the replay's first frame (as
        scripts/demo.sh): the service restarted with the camera on rtv."""
        self.set_source(rtv)
        self.c.sh(["systemctl", "restart", "retimed.service"], timeout=60)
        start = self.wait_for(
            "the virtual camera to stream",
            lambda: (self.status() or {}).get("camera", {}).get("stream_start_us"),
            20, 0.05)
        with open(os.path.join(REPO, "fixtures/demo", rtv[:-4] + ".json")) as f:
            n = json.load(f)["frames"]
        now = time.clock_gettime_ns(time.CLOCK_MONOTONIC) // 1000
        dur = max(0.1, n / FPS + 0.25 - (now - start) / 1e6)
        p = self.ctl("record", "--role", role, "--name", "boot " + role,
                     "--playback-start-us", str(start), "--duration",
                     "%.3f" % dur, "--frame-at-t0", "3", "--scene-fps",
                     str(FPS), "--json", timeout=60)
        t = json.loads(p.stdout)
        t = t.get("take", t)
        assert t["n_samples"] > 100, "take %s: %d samples" % (t["id"], t["n_samples"])
        return t

    def case_session(self):
        ref = self.record("reference", "ref.rtv")
        new = self.record("new", "new.rtv")
        ids = self.takes()
        assert ref["id"] in ids and new["id"] in ids, ids
        p = self.ctl("correspond", ref["id"], new["id"], "--column", "s_vy",
                     "--json")
        corr = json.loads(p.stdout)
        self.ctl("retime", "--ref", ref["id"], "--new", new["id"], "--column",
                 "s_vy", "--curves", TEST_DIR + "/curves.json", "-o",
                 "/tmp/retimed.json")
        out = json.loads(self.c.sh(["cat", "/tmp/retimed.json"]).stdout)
        assert len(out["warp"]) >= 2, "warp: %s" % out["warp"]
        moved = sum(abs(a["t"] - b["t"]) > 1e-6
                    for ca, cb in zip(json.load(open(os.path.join(
                        REPO, "fixtures/bouncing_ball_retiming/curves.json")))["curves"],
                        out["curves"])
                    for a, b in zip(ca["keys"], cb["keys"]))
        assert moved > 0, "no key moved"
        self.session = (ref, new)
        n_match = len(corr.get("matches", corr.get("pairs", [])))
        return "takes %d and %d samples, %s matches, %d keys moved" % (
            ref["n_samples"], new["n_samples"], n_match or "?", moved)

    def case_refused(self):
        p = self.ctl("status", user="rtother", check=False, timeout=15)
        assert p.returncode != 0, "rtother got an answer: " + p.stdout
        assert "ermission denied" in p.stderr, p.stderr
        return p.stderr.strip().splitlines()[0][:100]

    def case_owners(self):
        # The daemon must see each client's own uid (SO_PEERCRED): a take
        # is its maker's, and another member of the group may read it but
        # not remove it.
        ref = self.session[0]["id"]
        show = json.loads(self.ctl("takes", "show", ref, "--json").stdout)
        show = show.get("take", show)
        p = self.ctl("takes", "rm", ref, "--json", user="rtpeer", check=False)
        assert p.returncode != 0 and "-32011" in p.stdout, \
            "rtpeer removed rtuser's take: %s %s" % (p.stdout, p.stderr)
        uid = self.c.ids["rtuser"][0]
        j = self.journal("-u", "retimed.service")
        assert "uid %s " % uid in j, "the daemon never logged rtuser's uid %s" % uid
        assert show.get("owner_uid") == int(uid), \
            "owner_uid %s, not rtuser's %s" % (show.get("owner_uid"), uid)
        return "take %s owner_uid %s (rtuser); rtpeer's rm refused (-32011)" % (
            ref, show.get("owner_uid"))

    def case_watchdog(self):
        ids = self.takes()
        assert ids, "no takes before the watchdog case"
        before = self.show("retimed.service", "MainPID", "NRestarts")
        pid = int(before["MainPID"])
        # MainPID is in the container's pid namespace: signalled from there.
        self.c.sh(["kill", "-STOP", str(pid)])
        t0 = time.monotonic()

        def restarted():
            p = self.show("retimed.service", "MainPID", "ActiveState", "NRestarts")
            return (p["ActiveState"] == "active" and p["MainPID"] not in ("0", str(pid))
                    and p)
        limit = WATCHDOG_S + 10
        p = self.wait_for("the watchdog restart", restarted, limit + 5, 0.2)
        dt = time.monotonic() - t0
        assert dt <= limit, "restarted after %.1f s, more than %.0f s" % (dt, limit)
        assert int(p["NRestarts"]) == int(before["NRestarts"]) + 1, (before, p)
        j = self.journal("_PID=1", "-u", "retimed.service")
        assert "Watchdog timeout" in j, "no watchdog timeout in the journal:\n" + j
        st = self.wait_for("status after restart", lambda: self.status(), 20)
        after = self.takes()
        missing = [i for i in ids if i not in after]
        assert not missing, "takes lost: %s" % missing
        self.figures.append("watchdog restart %.1f s after SIGSTOP (WatchdogSec=10s)" % dt)
        return "SIGSTOP -> active again (new pid) in %.1f s; %d takes kept; %d takes listed" % (
            dt, len(ids), st["takes"])

    def case_reload(self):
        pid = self.main_pid()
        with open(self.conf) as f:
            orig = f.read()
        try:
            return self.reload(pid, orig)
        finally:
            # Whatever failed, the later cases get the installed file.
            with open(self.conf, "w") as f:
                f.write(orig)
            self.c.sh(["systemctl", "reload", "retimed.service"], check=False,
                      timeout=30)

    def reload(self, pid, orig):
        # max_clients = 1: a second client while one is connected is turned
        # away, which the default 64 never does. The first one asks
        # something: a full server makes room by closing a connection
        # that never sent a request (docs/protocol.md, max_clients).
        assert "max_clients = 64" in orig, "the installed config changed"
        with open(self.conf, "w") as f:
            f.write(orig.replace("max_clients = 64", "max_clients = 1"))
        self.c.sh(["systemctl", "reload", "retimed.service"], timeout=30)
        assert self.main_pid() == pid, "reload restarted the daemon"
        hold = ("import socket, time; s = socket.socket(socket.AF_UNIX); "
                "s.connect('/run/retimed/retimed.sock'); "
                "s.sendall(b'{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"status\"}\\n'); "
                "time.sleep(2)")
        h = subprocess.Popen(self.c.enter("rtuser") + ["python3", "-c", hold],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            time.sleep(1.0)
            p = self.ctl("status", check=False, timeout=15)
        finally:
            # Killing nsenter would leave its child holding the slot.
            h.wait(15)
        assert p.returncode != 0 and "too many clients (1 at most)" in p.stderr, \
            "a second client was served after max_clients = 1: %s %s" % (p.stdout, p.stderr)
        # A broken file: the running configuration stays.
        with open(self.conf, "w") as f:
            f.write(orig + "\n[server]\nno_such_key = 1\n")
        self.c.sh(["systemctl", "reload", "retimed.service"], timeout=30)
        assert self.main_pid() == pid, "the daemon restarted"
        p = self.ctl("status", check=False, timeout=15)
        assert p.returncode == 0, "no answer after a bad reload: " + p.stderr
        with open(self.conf, "w") as f:
            f.write(orig)
        self.c.sh(["systemctl", "reload", "retimed.service"], timeout=30)
        assert self.main_pid() == pid, "the daemon restarted"
        self.wait_for("status after reload", lambda: self.status(), 10)
        j = self.journal("-u", "retimed.service")
        assert "configuration reloaded from /etc/retimed/retimed.conf" in j, j[-2000:]
        assert "keeping the running configuration" in j, j[-2000:]
        return ("SIGHUP rereads (max_clients 64 -> 1: a 2nd client refused), "
                "a bad file keeps the running one, same pid")

    def case_stop(self):
        before = self.takes()
        self.set_source("ref.rtv")
        rec = subprocess.Popen(
            self.c.enter("rtuser") + ["retimectl", "record", "--role", "reference", "--name",
             "stopped", "--duration", "60", "--json"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            self.wait_for("a recording take",
                          lambda: (self.status() or {}).get("recording"), 15)
            time.sleep(1.0)
            t0 = time.monotonic()
            self.c.sh(["systemctl", "stop", "retimed.service"], timeout=60)
            stop_s = time.monotonic() - t0
            out, err = rec.communicate(timeout=30)
        finally:
            if rec.poll() is None:
                rec.kill()
                rec.wait(10)
        p = self.show("retimed.service", "ActiveState", "ExecMainStatus", "Result")
        assert p["ActiveState"] in ("inactive",) and p["ExecMainStatus"] == "0", \
            "after stop: %s" % p
        # The socket stays: the next client starts the daemon again.
        st = self.wait_for("status after stop", lambda: self.status(), 30)
        after = self.takes()
        new = [i for i in after if i not in before]
        assert len(new) == 1, "takes %s -> %s" % (before, after)
        assert all(i in after for i in before), "takes lost at stop"
        show = json.loads(self.ctl("takes", "show", new[0], "--json").stdout)
        show = show.get("take", show)
        assert show.get("name") == "stopped", show
        self.figures.append("stop with a take recording %.2f s" % stop_s)
        return "stop %.2f s, exit 0; the recording take %s (%s samples) saved; %d takes" % (
            stop_s, new[0], show.get("n_samples"), st["takes"])

    def security_score(self, text):
        for l in text.splitlines():
            if "Overall exposure level for retimed.service:" in l:
                return l.split(":", 1)[1].split()[0]
        raise AssertionError("no exposure level in: " + text[-500:])

    def case_security(self):
        self.wait_for("status", lambda: self.status(), 20)
        online = self.c.sh(["systemd-analyze", "security", "--no-pager",
                            "retimed.service"], check=False, timeout=60)
        off = self.c.sh(["systemd-analyze", "security", "--offline=true",
                         "--no-pager",
                         "/usr/local/lib/systemd/system/retimed.service"],
                        check=False, timeout=60)
        on_s = self.security_score(online.stdout + online.stderr)
        off_s = self.security_score(off.stdout + off.stderr)
        if on_s != off_s:
            a = set(online.stdout.splitlines())
            b = set(off.stdout.splitlines())
            raise AssertionError("running %s, offline %s; running only:\n%s\n"
                                 "offline only:\n%s" % (
                                     on_s, off_s, "\n".join(sorted(a - b)),
                                     "\n".join(sorted(b - a))))
        return "exposure %s running, %s offline" % (on_s, off_s)

    def case_user_unit(self):
        uid = self.c.sh(["id", "-u", "rtuser"]).stdout.strip()
        self.c.sh(["systemctl", "start", "user@%s.service" % uid], timeout=60)
        env = {"XDG_RUNTIME_DIR": "/run/user/" + uid}
        u = lambda *a, **kw: self.c.sh(["systemctl", "--user"] + list(a),
                                       user="rtuser", env=env, **kw)
        u("start", "retimed.socket", timeout=30)
        sock = "/run/user/%s/retimed.sock" % uid
        assert self.stat(sock)[:2] == ["600", "rtuser"], self.stat(sock)
        t0 = time.monotonic()
        st = self.wait_for("the user daemon",
                           lambda: (lambda p: p.returncode == 0 and json.loads(p.stdout))(
                               self.ctl("status", "--json", "--socket", sock,
                                        env=env, check=False, timeout=15)), 30)
        dt = time.monotonic() - t0
        p = u("show", "retimed.service", "--property=ActiveState,Type,StatusText,MainPID")
        p = dict(l.split("=", 1) for l in p.stdout.splitlines())
        assert p["ActiveState"] == "active" and p["Type"] == "notify", p
        assert p["StatusText"], p
        # Its own takes, in its own state directory.
        t = self.c.sh(["sh", "-c", "test -d ~/.local/state/retimed/takes && "
                       "stat -c '%a %U' ~/.local/state/retimed"],
                      user="rtuser", env=env).stdout.split()
        assert t[1] == "rtuser" and int(t[0], 8) & 0o022 == 0, t
        u("stop", "retimed.service", "retimed.socket", timeout=60)
        return "systemctl --user: socket %s 0600, activated in %.2f s, READY, STATUS=%r" % (
            sock, dt, p["StatusText"])

    # ---- the run ----
    def setup_users(self):
        # rtuser may use the socket (group retimed), rtother may not.
        self.c.sh(["useradd", "-m", "-d", "/home/rtuser", "-G", "retimed",
                   "-s", "/bin/sh", "rtuser"])
        self.c.sh(["useradd", "-M", "-G", "retimed", "-s", "/bin/sh", "rtpeer"])
        self.c.sh(["useradd", "-M", "-s", "/bin/sh", "rtother"])

    def case(self, name, fn):
        t0 = time.monotonic()
        try:
            what = fn()
            self.passed.append(name)
            log("ok - %s (%.1f s): %s" % (name, time.monotonic() - t0, what))
        except Exception as e:   # every case is reported, whatever it raised
            self.failed.append(name)
            msg = str(e) or type(e).__name__
            log("not ok - %s (%.1f s): %s" % (name, time.monotonic() - t0,
                                              msg.strip().replace("\n", "\n#   ")[:3000]))

    def keep_logs(self):
        j = self.journal("-b")
        with open(os.path.join(self.out, "journal.txt"), "w") as f:
            f.write(j)
        with open(os.path.join(self.out, "retimed.log"), "w") as f:
            # The system units, then every retimed process (the user
            # daemon's too).
            f.write(self.journal("-u", "retimed.service", "-u", "retimed.socket"))
            f.write(self.journal("_COMM=retimed"))
        log("# kept the container's journal and the daemon's log in %s" % self.out)

    def go(self):
        if os.geteuid() != 0:
            raise Skip("not root (systemd-nspawn needs it)")
        for tool in ("systemd-nspawn", "nsenter", "setpriv"):
            if not shutil.which(tool):
                raise Skip("%s missing (scripts/install-deps.sh installs "
                           "systemd-container)" % tool)
        os.makedirs(self.out, exist_ok=True)
        for f in ("journal.txt", "retimed.log"):
            try:
                os.unlink(os.path.join(self.out, f))
            except OSError:
                pass
        if not os.path.exists(os.path.join(self.build, "libvv4l2.so")):
            raise RuntimeError("no %s/libvv4l2.so: build it first" % self.build)
        t0 = time.monotonic()
        binds = self.install()
        self.c = Container(self.out, binds, "retimed-check-%d" % os.getpid())
        try:
            state = self.c.start()
            log("# booted in %.1f s (%s)" % (self.c.boot_s, state))
            self.figures.append("boot %.1f s" % self.c.boot_s)
            self.setup_users()
            self.case("sysusers", self.case_sysusers)
            self.case("tmpfiles", self.case_tmpfiles)
            self.case("socket-activation", self.case_socket_activation)
            self.case("session", self.case_session)
            self.case("refused", self.case_refused)
            self.case("owners", self.case_owners)
            self.case("watchdog", self.case_watchdog)
            self.case("reload", self.case_reload)
            self.case("stop", self.case_stop)
            self.case("security", self.case_security)
            self.case("user-unit", self.case_user_unit)
        except Skip:
            raise
        except BaseException:   # a signal too: keep what the journal says
            self.failed.append("(the run itself)")
            raise
        finally:
            if (self.failed or self.args.keep) and self.c.pid1:
                try:
                    self.keep_logs()
                except Exception as e:   # the container may be gone
                    log("# could not keep the journal: %s" % e)
            self.c.stop()
        log("# %s; whole run %.1f s" % ("; ".join(self.figures),
                                        time.monotonic() - t0))
        log("%d passed, %d failed" % (len(self.passed), len(self.failed)))
        return 1 if self.failed else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default=os.environ.get("RT_BUILD", "build"))
    ap.add_argument("--out", default=None)
    ap.add_argument("--keep", action="store_true",
                    help="keep the journal even when every case passed")
    args = ap.parse_args()
    if args.out is None:
        args.out = os.path.join(args.build, "check-systemd")
    t = Test(args)

    # timeout(1) and Ctrl-C end the run through the finally clauses, which
    # stop the container.
    def stop(sig, frame):
        raise KeyboardInterrupt("signal %d" % sig)
    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    try:
        return t.go()
    except Skip as e:
        log("SKIP: check-systemd: %s" % e)
        log("0 passed, 0 failed, 1 skipped")
        return 77


if __name__ == "__main__":
    sys.exit(main())
