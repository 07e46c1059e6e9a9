"""test_progress.py: long calls say how far they got, and a client that
gives up leaves nothing behind (issue 15, docs/protocol.md "Progress").

A 20 s generated take (1200 frames, built with gen-video; about 8 s to
analyse at the default analysis) is imported by
path:
- with the Python client: event.progress {id, done, total, rate,
  elapsed_s} arrives for the call before its reply, done grows, total is
  the take's frame count, and the call outlives a timeout shorter than
  the import (each progress starts it again);
- with a 0.3 s timeout and no progress yet: Timeout, the client sends
  "cancel", the daemon stops the import: no take of that name appears;
  the retry then makes exactly one;
- on a raw socket that sends take.import and closes: the daemon notices
  at its next progress line and stops: no take;
- with retimectl import on a pipe (not a terminal): no progress line.
After all that a small correspond is answered (NoImpulses: the compute
thread is free) and the daemon stops on SIGTERM with exit 0."""

import os
import subprocess
import time

import harness as h

GEN = os.path.join(h.BUILD, "tests", "gen-video")
SIG5 = {"t": [0, 1, 2, 3, 4], "s": [0, 1, 0, 1, 0]}


def long_take(tmp):
    out = os.path.join(tmp, "long.rtv")
    subprocess.run([GEN, "--seconds", "20", "--seed", "3", "-o", out],
                   check=True, stdout=subprocess.DEVNULL)
    return out


def names(c):
    return [t["name"] for t in c.take_list()]


def wait_gone(c, name, settle_s=4.0):
    """The daemon had settle_s to act on the cancel: still no take."""
    end = time.monotonic() + settle_s
    while time.monotonic() < end:
        h.check(name not in names(c), "a cancelled import made take %r"
                % name)
        time.sleep(0.2)


def with_progress(c, path):
    seen = []
    t0 = time.monotonic()
    take = c.take_import("watched", "reference", path=path, timeout=2.5,
                         on_progress=seen.append)
    took = time.monotonic() - t0
    print("import: %.1f s, %d progress events, last %r" %
          (took, len(seen), seen[-1] if seen else None))
    h.check(took > 2.5, "the import took %.1f s: too short to test the "
            "timeout's restart" % took)
    h.check(len(seen) >= 2, "%d progress events" % len(seen))
    dones = [p["done"] for p in seen]
    h.check(dones == sorted(dones) and dones[-1] > dones[0], dones)
    h.check(all(p["total"] == 1200 for p in seen), seen[-1])
    h.check(all(p["rate"] > 0 and p["elapsed_s"] > 0 for p in seen), seen)
    h.check(take["n_samples"] > 1100, take)


def timeout_cancels(c, path):
    try:
        c.take_import("timed-out", "reference", path=path, timeout=0.3)
        raise h.Failure("a 0.3 s import of 20 s of video returned")
    except h.retimed_client.Timeout:
        pass
    wait_gone(c, "timed-out")
    c.take_import("timed-out", "reference", path=path, timeout=60)
    h.check(names(c).count("timed-out") == 1, names(c))


def hang_up_cancels(d, c, path):
    s = h.raw_socket(d.sock)
    s.sendall(b'{"jsonrpc":"2.0","id":1,"method":"take.import","params":'
              b'{"name":"hung-up","role":"new","path":"%s"}}\n' %
              path.encode())
    time.sleep(0.3)
    s.close()
    wait_gone(c, "hung-up")


def ctl_quiet_on_a_pipe(d, path):
    env = dict(os.environ, RETIMED_SOCKET=d.sock)
    out = subprocess.run([h.RETIMECTL, "import", path, "--role", "new",
                          "--name", "piped"], env=env,
                         capture_output=True, text=True, timeout=60)
    h.check(out.returncode == 0, out.stderr)
    h.check("frames" not in out.stderr, "a progress line on a pipe: %r"
            % out.stderr)


def main(tmp):
    path = long_take(tmp)
    d = h.Daemon(tmp).start()
    c = d.client()
    with_progress(c, path)
    timeout_cancels(c, path)
    hang_up_cancels(d, c, path)
    ctl_quiet_on_a_pipe(d, path)
    h.expect_error(h.retimed_client.NoImpulses, c.correspond, SIG5, SIG5)
    c.close()
    h.check(d.stop() == 0, "retimed did not exit 0")


if __name__ == "__main__":
    h.run(main)
