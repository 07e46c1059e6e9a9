"""Helpers of the Blender acceptance tests (tests/blender/test_*.py), run
inside real Blender: ``blender -b --factory-startup --python test_x.py -- ARGS``.

Why: Blender's exit status is not reliable (a Python exception in a
--python script still exits 0), so every test collects its checks here,
prints one verdict line ``RTB-VERDICT <name> PASS|FAIL ...`` that the shell
wrapper greps, and calls sys.exit(1) on failure.

Also here: installing the add-on from the zip ``make blender-addon`` built
(as a user would), starting the real daemon (build/retimed) with a
temporary socket and state directory, optionally behind the virtual V4L2
device (LD_PRELOAD=build/libvv4l2.so, RT_VV4L2_SOURCE=<fixture .rtv>), and
pumping the add-on's session, which in background mode has no event loop:
Blender runs no timers and no modal operators with -b, so the test calls
the same ``Session.pump()`` the add-on's timer calls.
"""

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import traceback

import bpy


class Checks:
    def __init__(self, name):
        self.name = name
        self.n = 0
        self.failed = []

    def ok(self, cond, what):
        self.n += 1
        if cond:
            print("  ok   %s" % what)
        else:
            print("  FAIL %s" % what)
            self.failed.append(what)
        return bool(cond)

    def near(self, a, b, tol, what):
        good = a is not None and b is not None and abs(a - b) <= tol
        return self.ok(good, "%s: %s vs %s (tol %g)" % (what, _fmt(a), _fmt(b), tol))

    def verdict(self, extra=""):
        state = "PASS" if not self.failed else "FAIL"
        print("RTB-VERDICT %s %s checks=%d failed=%d%s"
              % (self.name, state, self.n, len(self.failed), (" " + extra) if extra else ""))
        sys.stdout.flush()
        if self.failed:
            sys.exit(1)


def _fmt(x):
    return "%.4f" % x if isinstance(x, float) else str(x)


def run(name, main):
    """Runs main(checks, args) and ends with the verdict; any exception
    (the add-on's or the test's) is a failure with its traceback."""
    checks = Checks(name)
    try:
        main(checks, parse_args())
    except SystemExit:
        raise
    except BaseException:
        traceback.print_exc()
        checks.ok(False, "the test ran to the end without an exception")
    finally:
        stop_all_daemons()
    checks.verdict()


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser()
    p.add_argument("--build", default=os.environ.get("RT_BUILD", "build"))
    p.add_argument("--shared", default=os.environ.get("RT_SHARED", "../shared"))
    p.add_argument("--zip", default="")
    p.add_argument("--work", default="")
    p.add_argument("--fixtures", default="")
    p.add_argument("--out", default="")
    a = p.parse_args(argv)
    a.build = os.path.abspath(a.build)
    a.shared = os.path.abspath(a.shared)
    a.zip = os.path.abspath(a.zip or os.path.join(a.build, "retimed_blender.zip"))
    a.work = a.work or tempfile.mkdtemp(prefix="rtb-")
    return a


# ---------------------------------------------------------------- add-on

def install_addon(zip_path):
    """Installs and enables the add-on from its zip, as Edit > Preferences
    > Add-ons > Install does (BLENDER_USER_SCRIPTS points at a temporary
    directory in the shell wrapper, so nothing lands in $HOME)."""
    import addon_utils
    if not os.path.isfile(zip_path):
        raise RuntimeError("no add-on zip at %s (make blender-addon)" % zip_path)
    bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
    addon_utils.enable("retimed_blender", default_set=True, handle_error=None)
    import retimed_blender
    return retimed_blender


def channels(idb):
    """The F-curves ``idb`` plays (its action's, in its slot on 4.4+),
    through the add-on's animdata module as the add-on reads them."""
    from retimed_blender import animdata
    return animdata.channels(animdata.action_of(idb), animdata.slot_key(idb))


def slot(idb):
    from retimed_blender import animdata
    return animdata.slot_key(idb)


def find_channel(idb, data_path, index):
    from retimed_blender import animdata
    return animdata.find_fcurve(animdata.action_of(idb), data_path, index,
                                animdata.slot_key(idb))


def set_socket(path):
    """The add-on preference (restarts the session on the new path)."""
    prefs = bpy.context.preferences.addons["retimed_blender"].preferences
    prefs.socket_path = path


def session():
    from retimed_blender import session as s
    return s.get()


def pump_until(pred, timeout, what, step=0.01):
    """Pumps the add-on's session (what its timer does) until pred()."""
    s = session()
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        s.pump()
        if pred():
            return True
        time.sleep(step)
    print("  (timed out after %.1f s waiting for %s)" % (timeout, what))
    return False


def op(fn, **kw):
    """Calls an operator; returns (result set, error text). bpy.ops raises
    RuntimeError when the operator reports an error: that is the message
    the user sees, so return it."""
    try:
        return fn(**kw), ""
    except RuntimeError as e:
        return {'CANCELLED'}, str(e)


# ---------------------------------------------------------------- daemon

_daemons = []


class Daemon:
    """The real daemon on a private socket and state dir; with ``source``,
    the camera is the virtual V4L2 device replaying that recorded take
    once (RT_VV4L2_LOOP=0), in real time, from when the daemon opens it."""

    def __init__(self, build, work, source=None, name="retimed", loop=False):
        self.build = build
        self.work = work
        self.sock = os.path.join(work, "retimed.sock")
        self.state = os.path.join(work, "state")
        self.log_path = os.path.join(work, "%s.log" % name)
        self.source = source
        self.loop = loop
        self.proc = None
        self.t_launch_us = None

    def start(self, timeout=15.0):
        exe = os.path.join(self.build, "retimed")
        if not os.access(exe, os.X_OK):
            raise RuntimeError("no daemon at %s (make)" % exe)
        os.makedirs(self.state, exist_ok=True)
        conf = os.path.join(self.work, "retimed.conf")
        if not os.path.exists(conf):
            open(conf, "w").close()
        env = dict(os.environ)
        args = [exe, "-c", conf, "-S", self.sock, "-s", self.state, "-v"]
        if self.source:
            env["LD_PRELOAD"] = os.path.join(self.build, "libvv4l2.so")
            env["RT_VV4L2_SOURCE"] = self.source
            env["RT_VV4L2_LOOP"] = "1" if self.loop else "0"
            env["RT_VV4L2_PATH"] = "/dev/video0"
            args += ["-d", "/dev/video0"]
        else:
            args += ["-d", "none"]
        if os.path.exists(self.sock):
            os.unlink(self.sock)
        self.log = open(self.log_path, "ab")
        self.t_launch_us = time.clock_gettime_ns(time.CLOCK_MONOTONIC) // 1000
        self.proc = subprocess.Popen(args, env=env, stdout=self.log, stderr=subprocess.STDOUT)
        _daemons.append(self)
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.proc.poll() is not None:
                raise RuntimeError("the daemon exited (%s):\n%s" % (self.proc.returncode, self.tail()))
            if os.path.exists(self.sock):
                return self
            time.sleep(0.02)
        raise RuntimeError("the daemon did not create %s in %.0f s:\n%s"
                           % (self.sock, timeout, self.tail()))

    def stop(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.proc = None
        if self in _daemons:
            _daemons.remove(self)

    def tail(self, n=40):
        try:
            with open(self.log_path, "rb") as f:
                lines = f.read().decode("utf-8", "replace").splitlines()
            return "\n".join(lines[-n:])
        except OSError:
            return "(no log)"


def stop_all_daemons():
    for d in list(_daemons):
        d.stop()


def wait_connected(timeout=10.0):
    s = session()
    s.refresh()
    return pump_until(lambda: s.connected, timeout, "the add-on to connect")


def camera_streaming(timeout=10.0):
    """Waits for status to say the camera streams with frames counted;
    returns the status camera object (or None)."""
    s = session()
    got = {}

    def ask():
        s.request("status", on_done=lambda r: got.update(r), on_error=lambda e: None)
    ask()
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        s.pump()
        cam = got.get("camera") or {}
        if cam.get("state") == "streaming" and (cam.get("frames") or 0) > 0:
            return cam, time.clock_gettime_ns(time.CLOCK_MONOTONIC) // 1000
        if "camera" in got:
            got.clear()
            ask()
        time.sleep(0.02)
    return None, None


def call(method, params=None, timeout=60.0, long=False):
    """A request through the add-on's session, waited for (tests only)."""
    s = session()
    job = s.request(method, params or {}, on_done=lambda r: None,
                    on_error=lambda e: None, long=long)
    pump_until(lambda: job.finished, timeout, method)
    if job.error is not None:
        raise RuntimeError("%s failed: %s" % (method, job.error.user_message()))
    return job.result


def read_json(path):
    with open(path) as f:
        return json.load(f)


def copytree(src, dst):
    if os.path.exists(dst):
        shutil.rmtree(dst)
    shutil.copytree(src, dst)
