"""test_limits.py: every limit of docs/protocol.md and malformed input,
against the real daemon (no camera, small limits set with --set): each
gets its error, the daemon stays up, the connection stays usable where the
spec says so, and another client keeps getting answers meanwhile."""

import json
import os
import resource
import socket
import subprocess
import time

import harness as h
import retimed_client as rc

LINE_CAP = 65536
OUT_CAP = 65536
MAX_CLIENTS = 4
STALL_S = 1


def csv_text(n, cols=("s",)):
    rows = ["t," + ",".join(cols)]
    for i in range(n):
        rows.append("%.6f,%s" % (i / 60.0, ",".join(
            "%.6f" % ((i * 7 + k) % 13 - 6) for k in range(len(cols)))))
    return "\n".join(rows) + "\n"


MALFORMED = [
    (b"{bad json", -32700),
    (b'{"jsonrpc":"2.0","id":1,"method":"status"} trailing', -32700),
    (b'{"jsonrpc":"2.0","id":1,"method":"status","x":1e999}', -32700),
    (b'{"jsonrpc":"2.0","id":1,"method":"st\xffatus"}', -32700),
    (b"[]", -32600),
    (b'[{"jsonrpc":"2.0","id":1,"method":"status"}]', -32600),
    (b"42", -32600),
    (b'{"id":1,"method":"status"}', -32600),
    (b'{"jsonrpc":"1.0","id":1,"method":"status"}', -32600),
    (b'{"jsonrpc":"2.0","id":null,"method":"status"}', -32600),
    (b'{"jsonrpc":"2.0","id":1,"method":5}', -32600),
    (b'{"jsonrpc":"2.0","id":1,"method":"status","params":3}', -32600),
    (b'{"jsonrpc":"2.0","id":1,"method":"status","param":{}}', -32600),
    (b'{"jsonrpc":"2.0","id":1,"method":"status","params":[1]}', -32602),
    (b'{"jsonrpc":"2.0","id":1,"method":"take.strat"}', -32601),
    (b'{"jsonrpc":"2.0","id":1,"method":"status","params":{"x":1}}', -32602),
    (b'{"jsonrpc":"2.0","id":1,"method":"take.get","params":{"id":5}}', -32602),
    (b'{"jsonrpc":"2.0","id":1,"method":"take.get","params":{}}', -32602),
    (b'{"jsonrpc":"2.0","id":1,"method":"take.get","params":{"id":"nope"}}', -32001),
    (b'{"jsonrpc":"2.0","id":1,"method":"take.stop"}', -32008),
    (b'{"jsonrpc":"2.0","id":1,"method":"take.start","params":{"role":"new","name":"x"}}', -32002),
    (b'{"jsonrpc":"2.0","id":1,"method":"take.start","params":{"role":"old","name":"x"}}', -32602),
    (b'{"jsonrpc":"2.0","id":1,"method":"hello","params":{"protocol":2}}', -32010),
    (b'{"jsonrpc":"2.0","id":1,"method":"subscribe","params":{"events":["signal"],"signal_rate_hz":100}}', -32602),
    (b'{"jsonrpc":"2.0","id":1,"method":"subscribe","params":{"events":["take","sound"]}}', -32602),
    (b'{"jsonrpc":"2.0","id":1,"method":"correspond","params":{"ref":{"t":[0],"s":[1]},"new":{"t":[0,1],"s":[1,2]}}}', -32003),
    (b'{"jsonrpc":"2.0","id":1,"method":"correspond","params":{"ref":{"t":[0,1],"s":[1]},"new":{"t":[0,1],"s":[1,2]}}}', -32006),
    (b'{"jsonrpc":"2.0","id":1,"method":"correspond","params":{"ref":{"t":[0,"a"],"s":[1,2]},"new":{"t":[0,1],"s":[1,2]}}}', -32602),
    (b'{"jsonrpc":"2.0","id":1,"method":"correspond","params":{"ref":{"t":[0,1],"s":[1,2]},"new":{"t":[0,1],"s":[1,2]},"params":{"nope":1}}}', -32602),
    (b'{"jsonrpc":"2.0","id":1,"method":"retime","params":{"ref":{"t":[0,1,2],"s":[1,2,1]},"new":{"t":[0,1,2],"s":[1,2,1]},"curves":{"fps":24,"curves":[{"name":"a","keys":[{"t":2,"v":0},{"t":1,"v":0}]}]}}}', -32006),
    (b'{"jsonrpc":"2.0","id":1,"method":"take.import","params":{"name":"x","role":"new","csv":"t,s\\n0,1\\n0.1,abc\\n"}}', -32006),
    (b'{"jsonrpc":"2.0","id":1,"method":"take.import","params":{"name":"x","role":"new"}}', -32602),
    (b'{"jsonrpc":"2.0","id":1,"method":"take.import","params":{"name":"x","role":"new","path":"/nonexistent.rtv"}}', -32006),
]


def malformed(d):
    s = h.raw_socket(d.sock)
    buf = [b""]
    for line, code in MALFORMED:
        r = h.rpc(s, line, buf)
        h.check(r.get("error", {}).get("code") == code,
                "%r: got %r, expected %d" % (line[:70], r, code))
        # The connection stays usable.
        ok = h.rpc(s, {"jsonrpc": "2.0", "id": 99, "method": "status"}, buf)
        h.check(ok.get("id") == 99 and "result" in ok, "after %r" % line[:60])
    # A NUL byte is a parse error too; a notification gets no reply.
    r = h.rpc(s, b'{"jsonrpc":"2.0","id":1,"method":"status"}\x00', buf)
    h.check(r["error"]["code"] == -32700, "NUL byte: %r" % r)
    s.sendall(b'{"jsonrpc":"2.0","method":"no.such"}\n\n  \r\n')
    r = h.rpc(s, {"jsonrpc": "2.0", "id": "s", "method": "status"}, buf)
    h.check(r["id"] == "s", "a notification was answered: %r" % r)
    s.close()


def line_cap(d):
    s = h.raw_socket(d.sock)
    buf = [b""]
    # The line before the long one is served, then one error, then EOF.
    s.sendall(b'{"jsonrpc":"2.0","id":1,"method":"status"}\n' +
              b'{"jsonrpc":"2.0","id":2,"method":"status","params":{"x":"' +
              b"a" * (LINE_CAP + 10) + b'"}}\n')
    r1 = json.loads(h.read_line(s, buf))
    r2 = json.loads(h.read_line(s, buf))
    h.check(r1.get("id") == 1 and "result" in r1, "first line: %r" % r1)
    e = r2.get("error", {})
    h.check(e.get("code") == -32007 and
            e.get("data", {}).get("limit") == "max_line_bytes",
            "long line: %r" % r2)
    h.check(h.read_line(s, buf) == b"", "connection not closed after the cap")
    s.close()


def client_cap(d):
    held = [d.client() for _ in range(MAX_CLIENTS - 1)]  # + the watcher
    s = h.raw_socket(d.sock)
    r = json.loads(h.read_line(s))
    h.check(r["error"]["code"] == -32007 and
            r["error"]["data"]["limit"] == "max_clients", "client cap: %r" % r)
    h.check(h.read_line(s) == b"", "refused client not closed")
    s.close()
    held.pop().close()
    time.sleep(0.2)
    c = d.client()      # room again
    c.status()
    c.close()
    for c in held:
        c.close()


def slow_reader(d, take_id, reply_bytes):
    """A client that sends requests and never reads: once its queue holds
    half its cap its requests are no longer run (so it costs the loop
    nothing), and it is cut off after client_stall_s with nothing taken."""
    s = h.raw_socket(d.sock)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    s.settimeout(2)
    req = (b'{"jsonrpc":"2.0","id":1,"method":"take.get","params":{"id":"' +
           take_id.encode() + b'","signals":true}}\n')
    sent = 0
    try:
        for _ in range(400):
            s.sendall(req)
            sent += 1
    except (BrokenPipeError, ConnectionResetError, socket.timeout):
        pass
    time.sleep(STALL_S + 1.5)
    got, closed = 0, False
    try:
        while True:
            chunk = s.recv(1 << 20)
            if not chunk:
                closed = True
                break
            got += len(chunk)
    except ConnectionResetError:
        closed = True
    except socket.timeout:
        pass
    s.close()
    h.check(closed and got < 4 * reply_bytes,
            "the slow reader was not cut off (sent %d requests, read %d "
            "bytes, replies of %d)" % (sent, got, reply_bytes))
    with open(d.log) as f:
        log = f.read()
    h.check("stopped reading" in log and "client_stall_s" in log,
            "no log of the cut-off")


def inflight(d):
    """A fifth long call in flight on one connection gets -32007."""
    s = h.raw_socket(d.sock)
    path = os.path.join(h.DEMO, "ref.rtv")
    lines = b"".join(
        ('{"jsonrpc":"2.0","id":%d,"method":"take.import","params":'
         '{"name":"i%d","role":"new","path":"%s"}}\n' % (i, i, path)).encode()
        for i in range(6))
    s.sendall(lines)
    buf = [b""]
    codes = {}
    for _ in range(6):
        r = json.loads(h.read_line(s, buf))
        codes[r["id"]] = r.get("error", {}).get("code", 0)
    h.check(sorted(codes.values()).count(-32007) == 2 and
            list(codes.values()).count(0) == 4, "inflight: %r" % codes)
    s.close()


def storage_full(tmp):
    """Writes past RLIMIT_FSIZE fail with EFBIG: -32005, no crash, no
    half take."""
    def small_files():
        resource.setrlimit(resource.RLIMIT_FSIZE, (32768, 32768))

    d = h.Daemon(os.path.join(tmp, "full"), preexec=small_files,
                 name="retimed-full")
    os.makedirs(d.tmp, exist_ok=True)
    d.start()
    c = d.client()
    e = h.expect_error(rc.StorageError, c.take_import, "big", "new",
                       csv=csv_text(3000, ("s", "a", "b")))
    h.check(e.data and e.data.get("errno") == "EFBIG" and "path" in e.data,
            "storage error data: %r" % e.data)
    small = c.take_import("small", "new", csv=csv_text(50))
    h.check([t["id"] for t in c.take_list()] == [small["id"]], "takes")
    h.check(os.listdir(os.path.join(d.state, "takes")) == [small["id"]],
            "a half take was left in takes/")
    h.check(d.stop() == 0, "retimed did not exit 0")


def disk_full(tmp):
    """A real full disk (a 256 KiB tmpfs as the state directory, when this
    machine lets root mount one): -32005 ENOSPC, then the next save works
    again once there is room."""
    base = os.path.join(tmp, "tmpfs")
    os.makedirs(base)
    mnt = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs",
                          base], stderr=subprocess.PIPE)
    if mnt.returncode != 0:
        print("test_limits: SKIPPING the ENOSPC case (cannot mount a tmpfs: "
              "%s); EFBIG covered it" % mnt.stderr.decode().strip())
        return
    d = h.Daemon(base, name="retimed-enospc")
    try:
        d.start()
        c = d.client()
        e = h.expect_error(rc.StorageError, c.take_import, "huge", "new",
                           csv=csv_text(20000, ("s", "a", "b")))
        h.check(e.data.get("errno") == "ENOSPC", "ENOSPC data %r" % e.data)
        h.check(c.take_list() == [], "a take listed after ENOSPC")
        h.check(os.listdir(os.path.join(d.state, "takes")) == [] and
                os.listdir(os.path.join(d.state, "tmp")) == [],
                "leftovers after ENOSPC")
        t = c.take_import("fits", "new", csv=csv_text(100))
        h.check(t["state"] == "saved", "save after ENOSPC")
        h.check(d.stop() == 0, "exit status")
    finally:
        if d.alive():
            d.kill9()
        subprocess.run(["umount", base])


def main(tmp):
    d = h.Daemon(tmp, args=[
        "--set", "server.max_line_bytes=%d" % LINE_CAP,
        "--set", "server.client_out_bytes=%d" % OUT_CAP,
        "--set", "server.max_clients=%d" % MAX_CLIENTS,
        "--set", "server.client_stall_s=%d" % STALL_S]).start()
    c = d.client()
    info = c.server_info["limits"]
    h.check(info["max_line_bytes"] == LINE_CAP and
            info["max_clients"] == MAX_CLIENTS and
            info["client_out_bytes"] == OUT_CAP and
            info["client_stall_s"] == STALL_S, "hello limits %r" % info)
    # By path: the CSV is bigger than the line cap.
    path = os.path.join(tmp, "big.csv")
    with open(path, "w") as f:
        f.write(csv_text(4000, ("s", "a")))
    big = c.take_import("big", "reference", path=path)
    reply_bytes = len(json.dumps(c.take_get(big["id"], signals=True)))
    h.check(reply_bytes > OUT_CAP, "take.get reply %d bytes" % reply_bytes)
    c.close()
    w = h.Watcher(d)
    malformed(d)
    line_cap(d)
    slow_reader(d, big["id"], reply_bytes)
    inflight(d)
    w.done()
    client_cap(d)
    h.check(d.alive(), "retimed died")
    h.check(d.stop() == 0, "retimed did not exit 0")
    storage_full(tmp)
    disk_full(tmp)


if __name__ == "__main__":
    h.run(main, limit_s=120)
