"""Protocol-level tests of retimed_client against a scripted fake server in
this process (a thread on a Unix socket in a temporary directory): hello,
framing (split writes, CRLF, blank lines, over-long lines), errors mapped
to their classes, timeouts with the late reply dropped, EOF mid-call,
events in poll and callback style, concurrent calls answered out of
order, the params each method sends, and a big request while the server
floods events. The tests against the real daemon are tests/integration/'s.
Run: python3 -m unittest discover -s client/python/tests
"""

import json
import os
import shutil
import socket
import sys
import tempfile
import threading
import time
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                os.pardir))

import retimed_client as rc  # noqa: E402

HELLO = {"protocol": 1, "server": "fake 0",
         "capabilities": ["takes", "events.signal"], "limits": {}}


class Fake:
    """One connection, driven by script(fake) on a thread; requests are
    recorded in self.seen; failures in self.failure."""

    def __init__(self, script):
        self.dir = tempfile.mkdtemp(prefix="rt-pytest.")
        self.path = os.path.join(self.dir, "s.sock")
        self.lsock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.lsock.bind(self.path)
        self.lsock.listen(4)
        self.script = script
        self.seen = []
        self.failure = None
        self.conn = None
        self.rfile = None
        self.thread = threading.Thread(target=self._main, daemon=True)
        self.thread.start()

    def _main(self):
        try:
            self.conn, _ = self.lsock.accept()
            self.rfile = self.conn.makefile("rb")
            self.script(self)
        except Exception as e:      # reported by stop()
            self.failure = repr(e)
        finally:
            # The file holds the socket open: close both, or no EOF.
            if self.rfile:
                self.rfile.close()
            if self.conn:
                self.conn.close()

    def request(self):
        line = self.rfile.readline()
        if not line:
            return None
        msg = json.loads(line.decode("utf-8"))
        self.seen.append(msg)
        return msg

    def expect(self, method):
        msg = self.request()
        if msg is None:
            raise AssertionError("EOF waiting for %r" % method)
        if msg.get("method") != method or msg.get("jsonrpc") != "2.0":
            raise AssertionError("expected %r, got %r" % (method, msg))
        return msg.get("id")

    def send(self, data):
        if isinstance(data, dict):
            data = json.dumps(data) + "\n"
        self.conn.sendall(data.encode("utf-8") if isinstance(data, str)
                          else data)

    def reply(self, rid, result):
        self.send({"jsonrpc": "2.0", "id": rid, "result": result})

    def error(self, rid, code, message, data=None):
        e = {"code": code, "message": message}
        if data is not None:
            e["data"] = data
        self.send({"jsonrpc": "2.0", "id": rid, "error": e})

    def hello(self):
        self.reply(self.expect("hello"), HELLO)

    def until_eof(self):
        while self.request() is not None:
            pass

    def stop(self, test):
        self.thread.join(10)
        self.lsock.close()
        shutil.rmtree(self.dir, ignore_errors=True)
        if self.failure:
            test.fail("fake server: " + self.failure)


class ClientTest(unittest.TestCase):

    def serve(self, script, **kw):
        fake = Fake(script)
        kw.setdefault("timeout", 5)
        client = rc.Client(fake.path, name="test", **kw)
        return fake, client

    def test_hello_and_split_reply_with_events(self):
        def script(f):
            f.hello()
            rid = f.expect("status")
            f.send('{"jsonrpc":"2.0","method":"event.health",'
                   '"params":{"reason":"fps_low"}}\r\n\n  \r\n'
                   '{"jsonrpc":"2.0","id":')
            time.sleep(0.03)
            f.send(json.dumps(rid))
            time.sleep(0.03)
            f.send(',"result":{"clients":1}}\n')
            f.until_eof()

        fake, c = self.serve(script)
        with c:
            self.assertEqual(c.server_info["server"], "fake 0")
            self.assertTrue(c.has_capability("events.signal"))
            self.assertFalse(c.has_capability("retime"))
            self.assertEqual(c.status(), {"clients": 1})
            evs = c.poll_events()
            self.assertEqual(evs, [rc.Event("event.health",
                                            {"reason": "fps_low"})])
            self.assertEqual(c.poll_events(), [])
        fake.stop(self)
        hello = fake.seen[0]
        self.assertEqual(hello["params"], {"client": "test", "protocol": 1})
        self.assertIsInstance(hello["id"], int)

    def test_errors_become_their_classes(self):
        def script(f):
            f.hello()
            f.error(f.expect("take.get"), -32001, "no such take 'zz'",
                    {"id": "zz"})
            f.error(f.expect("take.start"), -32602,
                    "invalid params: role: expected one of: reference, new",
                    {"field": "role", "expected": "one of: reference, new"})
            f.error(f.expect("x.new"), -31999, "from the future")
            f.expect("take.stop")
            f.error(None, -32700, "Parse error")     # a null id answers it
            f.until_eof()

        fake, c = self.serve(script)
        with c:
            with self.assertRaises(rc.NoSuchTake) as cm:
                c.take_get("zz")
            e = cm.exception
            self.assertEqual((e.code, e.message, e.data, e.method),
                             (-32001, "no such take 'zz'", {"id": "zz"},
                              "take.get"))
            self.assertIsInstance(e, rc.RPCError)
            self.assertIsInstance(e, rc.RetimedError)
            with self.assertRaises(rc.InvalidParams) as cm:
                c.take_start("sideways", "x")
            self.assertEqual(cm.exception.data["field"], "role")
            with self.assertRaises(rc.RPCError) as cm:
                c.call("x.new")
            self.assertIs(type(cm.exception), rc.RPCError)
            self.assertEqual(cm.exception.data, {})
            with self.assertRaises(rc.ParseError):
                c.take_stop()
        fake.stop(self)

    def test_timeout_then_late_reply_is_dropped(self):
        def script(f):
            f.hello()
            rid = f.expect("take.list")
            time.sleep(0.3)
            f.reply(rid, {"takes": ["late"]})
            # The client gave up and said so: a cancel notification.
            assert f.expect("cancel") is None
            f.reply(f.expect("status"), {"clients": 2})
            f.until_eof()

        fake, c = self.serve(script)
        with c:
            with self.assertRaises(rc.Timeout):
                c.call("take.list", timeout=0.1)
            self.assertEqual(c.status(), {"clients": 2})
        fake.stop(self)

    def test_eof_mid_call(self):
        def script(f):
            f.hello()
            f.expect("status")

        fake, c = self.serve(script)
        with self.assertRaises(rc.ConnectionClosed) as cm:
            c.status()
        self.assertIn("closed", str(cm.exception))
        self.assertIsInstance(cm.exception, ConnectionError)
        with self.assertRaises(rc.ConnectionClosed):
            c.status()
        c.close()
        fake.stop(self)

    def test_malformed_and_over_long_replies(self):
        def garbage(f):
            f.hello()
            f.expect("status")
            f.send("this is not json\n")
            f.until_eof()

        def too_long(f):
            f.hello()
            rid = f.expect("status")
            f.reply(rid, "x" * 5000)
            f.until_eof()

        def two_members(f):
            f.hello()
            rid = f.expect("status")
            f.send({"jsonrpc": "2.0", "id": rid, "result": 1,
                    "error": {"code": 1, "message": "m"}})
            f.until_eof()

        for script, kw in ((garbage, {}), (too_long, {"max_line_bytes": 4096}),
                           (two_members, {})):
            fake, c = self.serve(script, **kw)
            with self.assertRaises(rc.ProtocolError):
                c.status()
            c.close()
            fake.stop(self)

    def test_hello_refused_or_unreachable(self):
        def refuse(f):
            f.error(f.expect("hello"), -32010, "unsupported protocol 1",
                    {"requested": 1, "supported": [2]})

        fake = Fake(refuse)
        with self.assertRaises(rc.UnsupportedProtocol) as cm:
            rc.Client(fake.path, timeout=5)
        self.assertEqual(cm.exception.data["supported"], [2])
        fake.stop(self)
        with self.assertRaises(rc.ConnectionClosed) as cm:
            rc.Client("/nonexistent/retimed.sock", timeout=1)
        self.assertIn("is retimed running", str(cm.exception))
        # $RETIMED_SOCKET at a plain file: said, not "refused".
        with tempfile.NamedTemporaryFile() as f:
            with self.assertRaises(rc.ConnectionClosed) as cm:
                rc.Client(f.name, timeout=1)
            self.assertIn("not a socket but a regular file",
                          str(cm.exception))

    def test_params_sent_and_results_unwrapped(self):
        def script(f):
            f.hello()
            while True:
                msg = f.request()
                if msg is None:
                    return
                m = msg["method"]
                res = {"take": {"id": "a"}}
                if m in ("subscribe", "unsubscribe"):
                    res = {"subscribed": ["take"]}
                elif m == "take.list":
                    res = {"takes": []}
                elif m == "take.delete":
                    res = {"deleted": "a"}
                f.reply(msg["id"], res)

        fake, c = self.serve(script)
        with c:
            self.assertEqual(c.take_start("new", "x", frame_at_t0=1),
                             {"id": "a"})
            c.take_start("reference", "y", playback_start_us=123,
                         keep_frames=True)
            c.correspond("r1", rc.signal([0, 0.5], [1, 2]), params={"a": 1})
            c.retime("r1", "n1", {"fps": 24, "curves": []},
                     channels=("location Z",), ref_frame_at_t0=1.5)
            self.assertEqual(c.subscribe(["take"], signal_rate_hz=30),
                             ["take"])
            c.unsubscribe()
            self.assertEqual(c.take_list(), [])
            self.assertEqual(c.take_delete("a"), "a")
            with self.assertRaises(ValueError):
                c.correspond("r1", {"t": [0, 1], "s": [float("nan"), 1]})
            self.assertEqual(c.status(), {"take": {"id": "a"}})
        fake.stop(self)
        params = [m.get("params") for m in fake.seen[1:]]
        self.assertEqual(params, [
            {"role": "new", "name": "x", "frame_at_t0": 1},
            {"role": "reference", "name": "y", "playback_start_us": 123,
             "keep_frames": True},
            {"ref": "r1", "new": {"t": [0.0, 0.5], "s": [1.0, 2.0]},
             "params": {"a": 1}},
            {"ref": "r1", "new": "n1", "curves": {"fps": 24, "curves": []},
             "ref_frame_at_t0": 1.5, "channels": ["location Z"]},
            {"events": ["take"], "signal_rate_hz": 30},
            {},
            None,
            {"id": "a"},
            None,   # status: the NaN request was never sent
        ])
        ids = [m["id"] for m in fake.seen]
        self.assertEqual(len(set(ids)), len(ids))

    def test_callback_style_and_concurrent_calls(self):
        got, threads = [], set()
        both = threading.Event()

        def on_event(ev):
            got.append(ev)
            threads.add(threading.current_thread().name)

        def script(f):
            f.hello()
            a, b = f.request(), f.request()
            f.send({"jsonrpc": "2.0", "method": "event.take",
                    "params": {"state": "started"}})
            # Answered in the opposite order: replies are matched by id.
            f.reply(b["id"], b["params"])
            f.reply(a["id"], a["params"])
            f.until_eof()

        fake, c = self.serve(script, on_event=on_event)
        out = {}

        def worker(n):
            out[n] = c.call("echo", {"n": n})
            if len(out) == 2:
                both.set()

        with c:
            ts = [threading.Thread(target=worker, args=(n,)) for n in (1, 2)]
            for t in ts:
                t.start()
            for t in ts:
                t.join(5)
            self.assertTrue(both.is_set())
            self.assertEqual(out, {1: {"n": 1}, 2: {"n": 2}})
            deadline = time.monotonic() + 5
            while not got and time.monotonic() < deadline:
                time.sleep(0.01)
            self.assertEqual(got, [rc.Event("event.take",
                                            {"state": "started"})])
            self.assertEqual(threads, {"retimed-client"})
        fake.stop(self)

    def test_big_request_while_events_flood(self):
        ev = json.dumps({"jsonrpc": "2.0", "method": "event.signal",
                         "params": {"t_s": 1, "values": {"s": 0.5}}}) + "\n"

        def script(f):
            f.hello()
            f.send(ev * 40000)      # blocks until the client reads
            f.reply(f.expect("retime"), {"ok": True})
            f.until_eof()

        fake, c = self.serve(script, max_events=100, timeout=120)
        keys = [{"t": i, "v": 0.25 * i} for i in range(200000)]
        with c:
            res = c.retime("a", "b", {"fps": 24, "curves": [
                {"name": "x", "keys": keys}]})
            self.assertEqual(res, {"ok": True})
            evs = c.poll_events()
            self.assertEqual(len(evs), 100)
            self.assertEqual(c.events_dropped, 40000 - 100)
        fake.stop(self)

    def test_next_event_and_fileno(self):
        def script(f):
            f.hello()
            time.sleep(0.05)
            f.send({"jsonrpc": "2.0", "method": "event.signal",
                    "params": {"values": {"s": 1}}})
            f.until_eof()

        fake, c = self.serve(script)
        with c:
            self.assertGreaterEqual(c.fileno(), 0)
            ev = c.next_event(timeout=5)
            self.assertEqual(ev.method, "event.signal")
            self.assertIsNone(c.next_event(timeout=0.05))
        fake.stop(self)

    def test_default_socket_path(self):
        saved = {k: os.environ.get(k)
                 for k in ("RETIMED_SOCKET", "XDG_RUNTIME_DIR")}
        d = tempfile.mkdtemp(prefix="rt-xdg.")
        try:
            os.environ["RETIMED_SOCKET"] = "/tmp/explicit.sock"
            os.environ["XDG_RUNTIME_DIR"] = d
            self.assertEqual(rc.default_socket_path(), "/tmp/explicit.sock")
            os.environ["RETIMED_SOCKET"] = ""
            self.assertEqual(rc.default_socket_path(), rc.SYSTEM_SOCKET)
            open(os.path.join(d, "retimed.sock"), "w").close()
            self.assertEqual(rc.default_socket_path(),
                             os.path.join(d, "retimed.sock"))
            del os.environ["XDG_RUNTIME_DIR"]
            self.assertEqual(rc.default_socket_path(), rc.SYSTEM_SOCKET)
        finally:
            shutil.rmtree(d)
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v

    def test_take_context_record_and_import_csv(self):
        meta = {"id": "20261224-1", "state": "recording"}

        def script(f):
            f.hello()
            f.reply(f.expect("take.start"), {"take": meta})
            f.reply(f.expect("take.stop"), {"take": dict(meta, state="saved")})
            f.reply(f.expect("take.start"), {"take": meta})
            f.reply(f.expect("take.stop"), {"take": dict(meta, state="saved")})
            f.reply(f.expect("take.import"), {"take": {"id": "imp"}})
            f.until_eof()

        fake, c = self.serve(script)
        tmp = tempfile.mkdtemp(prefix="rt-pytest.")
        try:
            with c:
                with self.assertRaises(KeyError):
                    with c.take("new", "retake") as rec:
                        self.assertEqual(rec.started["state"], "recording")
                        raise KeyError("the block fails")
                # Stopped all the same: the camera is not left recording.
                self.assertEqual(rec.take["state"], "saved")
                self.assertEqual(c.record("new", "r", 0.01)["state"], "saved")
                csv = os.path.join(tmp, "mine.csv")
                with open(csv, "w") as f:
                    f.write("t,s\n0,0\n0.1,1\n")
                self.assertEqual(c.import_csv(csv, "new")["id"], "imp")
                fifo = os.path.join(tmp, "pipe.csv")
                os.mkfifo(fifo)
                with self.assertRaises(rc.RetimedError):
                    c.import_csv(fifo, "new")     # refused, never blocks
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        fake.stop(self)
        imp = fake.seen[-1]["params"]
        self.assertEqual(imp["csv"], "t,s\n0,0\n0.1,1\n")
        self.assertEqual(imp["name"], "mine.csv")
        self.assertNotIn("path", imp)

    def test_on_event_by_name(self):
        got = []
        done = threading.Event()

        def script(f):
            f.hello()
            rid = f.expect("subscribe")
            f.reply(rid, {"subscribed": ["take"]})
            f.send({"jsonrpc": "2.0", "method": "event.health",
                    "params": {"reason": "x"}})
            f.send({"jsonrpc": "2.0", "method": "event.take",
                    "params": {"event": "started"}})
            f.until_eof()

        fake, c = self.serve(script)
        with c:
            c.on("take", lambda p: (got.append(p), done.set()))
            self.assertTrue(done.wait(5))
        fake.stop(self)
        self.assertEqual(got, [{"event": "started"}])
        self.assertEqual(fake.seen[1]["params"], {"events": ["take"]})

    def test_preview_params_and_match_events(self):
        """take_start's preview_* params go out as given, the result's
        preview comes back on the TakeMeta; on("match_unmatched")
        subscribes to the "match" topic and gets only its method."""
        got = []
        done = threading.Event()

        def script(f):
            f.hello()
            rid = f.expect("take.start")
            f.reply(rid, {"take": {"id": "t1"},
                          "preview": {"ref": "r1", "column": "s_vy", "ref_impulses": 4}})
            rid = f.expect("subscribe")
            f.reply(rid, {"subscribed": ["match"]})
            f.send({"jsonrpc": "2.0", "method": "event.match",
                    "params": {"new_t": 1.0}})
            f.send({"jsonrpc": "2.0", "method": "event.match_unmatched",
                    "params": {"new_t": 1.4}})
            f.until_eof()

        fake, c = self.serve(script)
        with c:
            take = c.take_start("new", "n", preview_ref="r1", preview_column="s_vy",
                                preview_params={"delta_e_min": 2})
            self.assertEqual(take["preview"]["ref_impulses"], 4)
            c.on("match_unmatched", lambda p: (got.append(p), done.set()))
            self.assertTrue(done.wait(5))
        fake.stop(self)
        self.assertEqual(fake.seen[1]["params"], {
            "role": "new", "name": "n", "preview_ref": "r1",
            "preview_column": "s_vy", "preview_params": {"delta_e_min": 2}})
        self.assertEqual(fake.seen[2]["params"], {"events": ["match"]})
        self.assertEqual(got, [{"new_t": 1.4}])

    def test_long_calls_outwait_the_default(self):
        def script(f):
            f.hello()
            rid = f.expect("correspond")
            time.sleep(0.8)     # past the client's 0.3 s, within 600 s
            f.reply(rid, {"pairs": []})
            f.until_eof()

        # (A quick call past the client's timeout raises Timeout:
        # test_timeout_then_late_reply_is_dropped.)
        fake, c = self.serve(script, timeout=0.3)
        with c:
            self.assertEqual(c.correspond("a", "b"), {"pairs": []})
        fake.stop(self)

    def test_monotonic_us_is_clock_monotonic(self):
        a = rc.monotonic_us()
        b = time.clock_gettime_ns(time.CLOCK_MONOTONIC) // 1000
        self.assertLess(abs(b - a), 1000000)


if __name__ == "__main__":
    unittest.main()
