"""test_hostile.py: the hostile-input catalogue of docs/reliability.md
("Hostile input") against the real daemon with the virtual camera, for
what test_limits.py does not already send: the CSV and curve readers'
limits (line length, columns, curves), deep nesting (at and past
jansson's limit), huge numbers (literals out of range, in-range extremes
in params, signals and curves), NaN/Infinity (JSON literals, CSV cells,
strings), duplicate and unsorted keys (JSON members, curve keys, signal
times, CSV rows), empty takes (a take stopped before its second sample,
empty inline signals, CSV and curves), path-like take names and ids
(`../x`: stored verbatim as names, never as paths; nothing written
outside the state directory; ids that are paths are unknown takes),
unknown methods, wrong types, requests during a take, and clients that
connect and never send, or stall in the middle of a line. Each input gets
its documented error (code, and the field or place named where the spec
says so), the connection stays usable, and another client keeps getting
answers within 1 s throughout; at the end the daemon exits 0 and a
restart finds the same takes."""

import json
import math
import os
import time

import harness as h

REF = os.path.join(h.DEMO, "ref.rtv")
SIG = {"t": [0, 1, 2, 3], "s": [1, 2, 1, 0]}
SIG5 = {"t": [0, 1, 2, 3, 4], "s": [0, 1, 0, 1, 0]}
# Two clear impulses over a little texture, 3 s at 60 Hz: a pair that
# matches (correspond refuses a pair with no impulse, -32004).
SIGI = {"t": [i / 60 for i in range(180)],
        "s": [8.0 if i in (40, 120) else 0.1 * math.sin(1.7 * i)
              for i in range(180)]}


def req(method, params=None, rid=1):
    r = {"jsonrpc": "2.0", "id": rid, "method": method}
    if params is not None:
        r["params"] = params
    return json.dumps(r).encode()


def curves(keys, fps=24):
    return {"fps": fps, "curves": [{"name": "a", "keys": keys}]}


class Conn:
    """A raw connection: send one line, check the error, check the
    connection still answers."""

    def __init__(self, d):
        self.s = h.raw_socket(d.sock)
        self.buf = [b""]
        self.n = 0

    def expect(self, line, code, what, field=None, where=None, rid=1):
        r = h.rpc(self.s, line, self.buf)
        e = r.get("error")
        h.check(e is not None and e.get("code") == code,
                "%s: got %.300r, expected %d" % (what, r, code))
        h.check(r.get("id") == (rid if code not in (-32700,) else None),
                "%s: id %r" % (what, r.get("id")))
        data = e.get("data") or {}
        if field is not None:
            h.check(data.get("field") == field,
                    "%s: field %r, expected %r" % (what, data, field))
        if where is not None:
            h.check(data.get("where") == where,
                    "%s: where %r, expected %r" % (what, data, where))
        ok = h.rpc(self.s, req("status", rid="after"), self.buf)
        h.check(ok.get("id") == "after" and "result" in ok,
                "%s: the connection is not usable after it" % what)
        self.n += 1
        return e

    def result(self, line, what):
        r = h.rpc(self.s, line, self.buf)
        h.check("result" in r, "%s: %.300r" % (what, r))
        return r["result"]

    def close(self):
        self.s.close()


def past_limits(k):
    """Lines and sizes past the readers' limits (the protocol line cap:
    test_limits.py)."""
    k.expect(req("take.import", {"name": "x", "role": "new",
                                 "csv": "t,s\n0," + "1" * 5000 + "\n0.1,2\n"}),
             -32007, "a CSV line over 4096 bytes", where="params.csv:2")
    k.expect(req("take.import", {"name": "x", "role": "new", "csv": "t," +
                                 ",".join("c%d" % i for i in range(300)) +
                                 "\n"}),
             -32007, "a CSV header of 301 columns", where="params.csv:1")
    k.expect(req("retime", {"ref": SIG5, "new": SIG5, "curves": {
        "fps": 24, "curves": [{"name": "c%d" % i, "keys": [{"t": 1, "v": 0}]}
                              for i in range(4097)]}}),
        -32007, "4097 curves", where="params.curves.curves")


def nesting(k):
    # jansson's JSON_PARSER_MAX_DEPTH is 2048; the envelope and params
    # objects are two levels.
    deep = b'{"jsonrpc":"2.0","id":1,"method":"status","params":{"x":' + \
        b"[" * 2000 + b"]" * 2000 + b"}}"
    k.expect(deep, -32602, "2002 levels (parsed, then an unknown param)",
             field="x")
    too = b'{"jsonrpc":"2.0","id":1,"method":"status","params":' + \
        b"[" * 3000 + b"]" * 3000 + b"}"
    e = k.expect(too, -32700, "3001 levels")
    h.check("depth" in e["data"]["message"], "nesting message %r" % e)
    obj = b'{"jsonrpc":"2.0","id":1,"method":"status","params":' + \
        b'{"a":' * 2100 + b"1" + b"}" * 2100 + b"}"
    k.expect(obj, -32700, "2101 nested objects")


def huge_numbers(k):
    k.expect(b'{"jsonrpc":"2.0","id":18446744073709551616,"method":"status"}',
             -32700, "id 2^64")
    k.expect(b'{"jsonrpc":"2.0","id":1,"method":"status","params":{"x":-1e400}}',
             -32700, "-1e400")
    k.expect(b'{"jsonrpc":"2.0","id":1,"method":"take.get","params":'
             b'{"id":"x","signals":1' + b"0" * 400 + b"}}",
             -32700, "a 401-digit integer")
    k.expect(req("take.start", {"role": "new", "name": "x",
                                "playback_start_us": 2 ** 63 - 1}),
             -32602, "playback_start_us 2^63-1", field="playback_start_us")
    k.expect(req("take.start", {"role": "new", "name": "x",
                                "scene_fps": 1e308}),
             -32602, "scene_fps 1e308", field="scene_fps")
    k.expect(req("camera.set", {"exposure_max_100us": 1e30}), -32602,
             "exposure 1e30", field="exposure_max_100us")
    k.expect(req("hello", {"protocol": 2 ** 62}), -32010, "protocol 2^62")
    # In range but extreme: answered (four samples hold no impulse pair:
    # the documented -32004, never an empty result), the connection
    # usable after it.
    k.expect(req("correspond", {
        "ref": {"t": [0, 1, 2, 3], "s": [1e308, -1e308, 1e308, 0]},
        "new": SIG}), -32004, "signal values +-1e308")
    r = k.result(req("retime", {"ref": SIGI, "new": SIGI, "curves": curves(
        [{"t": 1, "v": 1e308}, {"t": 2, "v": -1e308}])}), "curve values 1e308")
    vals = [x["v"] for x in r["curves"][0]["keys"]]
    h.check(vals == [1e308, -1e308], "values changed: %r" % vals)
    # No impulse at all: refused (-32004), never a silent warp.
    k.expect(req("retime", {"ref": SIG5, "new": SIG5, "curves": curves(
        [{"t": 1, "v": 0}, {"t": 2, "v": 1}])}), -32004, "retime, no impulse")
    k.expect(req("correspond", {"ref": SIG, "new": SIG,
                                "params": {"delta_e_min": 1e308}}),
             -32004, "delta_e_min 1e308")
    # An unknown analysis parameter says what there is, in protocol words.
    e = k.expect(req("correspond", {"ref": SIG, "new": SIG, "params": {"bogus": 1}}),
                 -32602, "unknown analysis parameter", field="params.bogus")
    exp = e["data"].get("expected", "")
    h.check(exp.startswith("one of: delta_e_min, ") and "--param" not in exp,
            "unknown analysis parameter: expected %r" % exp)


def non_finite(k):
    for lit in (b"NaN", b"Infinity", b"-Infinity", b"nan", b"inf"):
        k.expect(b'{"jsonrpc":"2.0","id":1,"method":"correspond","params":'
                 b'{"ref":{"t":[0,1,2],"s":[0,' + lit + b',0]},"new":'
                 b'{"t":[0,1,2],"s":[0,1,0]}}}', -32700,
                 "%s in an inline signal" % lit.decode())
    k.expect(b'{"jsonrpc":"2.0","id":1,"method":"retime","params":{"ref":'
             b'{"t":[0,1,2],"s":[0,1,0]},"new":{"t":[0,1,2],"s":[0,1,0]},'
             b'"curves":{"fps":24,"curves":[{"name":"a","keys":'
             b'[{"t":1,"v":NaN}]}]}}}', -32700, "NaN in a curve")
    k.expect(req("correspond", {"ref": {"t": [0, 1], "s": ["NaN", 1]},
                                "new": SIG}),
             -32602, "the string 'NaN' as a sample", field="ref.s[0]")
    for cell, what in (("nan", "NaN"), ("-inf", "infinite"),
                       ("1e999", "infinite")):
        e = k.expect(req("take.import", {
            "name": "x", "role": "new",
            "csv": "t,s\n0,1\n0.1,%s\n0.2,0\n" % cell}),
            -32006, "CSV cell %s" % cell, where="params.csv:3")
        h.check(what in e["message"], "CSV %s: %r" % (cell, e))
    k.expect(req("correspond", {"ref": SIG, "new": SIG,
                                "params": {"delta_e_min": "inf"}}),
             -32602, "delta_e_min 'inf'", field="params.delta_e_min")


def duplicates(k):
    k.expect(b'{"jsonrpc":"2.0","id":1,"method":"status","id":2}', -32700,
             "a duplicate envelope member")
    k.expect(b'{"jsonrpc":"2.0","id":1,"method":"take.get","params":'
             b'{"id":"a","id":"b"}}', -32700, "a duplicate param")
    k.expect(b'{"jsonrpc":"2.0","id":1,"method":"retime","params":{"ref":'
             b'{"t":[0,1,2],"s":[0,1,0]},"new":{"t":[0,1,2],"s":[0,1,0]},'
             b'"curves":{"fps":24,"fps":25,"curves":[]}}}', -32700,
             "a duplicate member in the curves")
    k.expect(req("retime", {"ref": SIG5, "new": SIG5, "curves": curves(
        [{"t": 1, "v": 0}, {"t": 1, "v": 1}])}), -32006,
        "two keys at one time", where="params.curves.curves[0].keys[1].t")
    k.expect(req("retime", {"ref": SIG5, "new": SIG5, "curves": curves(
        [{"t": 2, "v": 0}, {"t": 1, "v": 1}])}), -32006,
        "unsorted keys", where="params.curves.curves[0].keys[1].t")
    k.expect(req("correspond", {"ref": {"t": [0, 1, 1, 3], "s": [1, 2, 1, 0]},
                                "new": SIG}),
             -32006, "a repeated signal time", where="params.ref")
    k.expect(req("correspond", {"ref": SIG,
                                "new": {"t": [0, 2, 1, 3], "s": [1, 2, 1, 0]}}),
             -32006, "unsorted signal times", where="params.new")
    k.expect(req("take.import", {"name": "x", "role": "new",
                                 "csv": "t,s\n0,1\n0.1,1\n0.1,2\n"}),
             -32006, "a repeated CSV time", where="params.csv:4")
    k.expect(req("take.import", {"name": "x", "role": "new",
                                 "csv": "t,s\n0,1\n0.2,1\n0.1,2\n"}),
             -32006, "unsorted CSV times", where="params.csv:4")
    k.expect(req("take.import", {"name": "x", "role": "new",
                                 "csv": "t,s,s\n0,1,1\n0.1,1,2\n"}),
             -32006, "a repeated CSV column", where="params.csv:1")


def empty_inputs(k):
    k.expect(req("correspond", {"ref": {"t": [], "s": []}, "new": SIG}),
             -32003, "an empty inline signal", field="ref")
    k.expect(req("correspond", {"ref": {}, "new": SIG}),
             -32602, "an inline signal without t")
    k.expect(req("take.import", {"name": "x", "role": "new", "csv": ""}),
             -32006, "an empty CSV", where="params.csv:1")
    k.expect(req("take.import", {"name": "x", "role": "new", "csv": "t,s\n"}),
             -32003, "a CSV with a header only", where="params.csv:1")
    k.expect(req("retime", {"ref": SIG5, "new": SIG5,
                            "curves": {"fps": 24, "curves": []}}),
             -32006, "no curves", where="params.curves")
    k.expect(req("retime", {"ref": SIG5, "new": SIG5, "curves": curves([])}),
             -32006, "a curve without keys",
             where="params.curves.curves[0].keys")
    k.expect(req("take.start", {"role": "new", "name": ""}), -32602,
             "an empty name", field="name")
    k.expect(req("take.start", {"role": "new", "name": "x" * 129}), -32602,
             "a 129-byte name", field="name")
    k.expect(req("take.import", {"name": "a\nb", "role": "new",
                                 "csv": "t,s\n0,1\n0.1,2\n"}), -32602,
             "a name with a LF", field="name")
    k.expect(req("take.rename", {"id": "x", "name": "a\x7fb"}), -32602,
             "a name with DEL", field="name")
    k.expect(b'{"jsonrpc":"2.0","id":1,"method":"take.start","params":'
             b'{"role":"new","name":"a\\u0000b"}}', -32700, "a name with NUL")


def paths(d, k):
    """Names are text, never paths; ids that look like paths are unknown."""
    names = ["../x", "../../../../etc/retimed-x/", "/tmp/x", "..", ".",
             "a/b\\c", "~root", "$(touch x)", "x" * 128]
    ids = []
    for n in names:
        t = k.result(req("take.import", {
            "name": n, "role": "new", "csv": "t,s\n0,1\n0.1,2\n0.2,1\n"}),
            "take named %r" % n)["take"]
        h.check(t["name"] == n, "name %r stored as %r" % (n, t["name"]))
        ids.append(t["id"])
    live = k.result(req("take.start", {"role": "new", "name": "../live"}),
                    "take.start named ../live")["take"]
    time.sleep(0.3)
    stop = k.result(req("take.stop"), "take.stop of ../live")["take"]
    h.check(stop["name"] == "../live" and stop["state"] == "saved",
            "live take %r" % stop)
    ids.append(stop["id"])
    k.result(req("take.rename", {"id": ids[0], "name": "../../y"}),
             "rename to ../../y")
    for i in ids:
        h.check(i and all(ch in "abcdefghijklmnopqrstuvwxyz0123456789-"
                          for ch in i) and len(i) <= 64, "id %r" % i)
    for bad in ("../x", "../../etc/passwd", "..", ".", "", "/", "takes",
                "../" + ids[1], ids[1] + "/../" + ids[2], "a" * 5000):
        for m in ("take.get", "take.export", "take.delete", "take.save"):
            k.expect(req(m, {"id": bad}), -32001, "%s id %.40r" % (m, bad))
        k.expect(req("take.rename", {"id": bad, "name": "n"}), -32001,
                 "take.rename id %.40r" % bad)
        k.expect(req("correspond", {"ref": bad, "new": SIG}), -32001,
                 "correspond ref %.40r" % bad)
    k.expect(req("take.import", {"name": "x", "role": "new",
                                 "path": "../x.csv"}),
             -32602, "a relative import path", field="path")
    for p in ("/", "/etc/passwd", d.state, d.state + "/takes/" + ids[1]):
        k.expect(req("take.import", {"name": "x", "role": "new", "path": p}),
                 -32006, "import path %s" % p, where="params.path")
    # Nothing was written anywhere but the state directory's own layout.
    found = set()
    for root, dirs, files in os.walk(d.tmp):
        for f in dirs + files:
            found.add(os.path.relpath(os.path.join(root, f), d.tmp))
    want = {"sock", os.path.basename(d.log), "state", "state/takes",
            "state/tmp"}
    for i in ids:
        want |= {"state/takes/" + i, "state/takes/%s/meta.json" % i,
                 "state/takes/%s/signals.csv" % i}
    h.check(found == want, "files besides the takes: %r" %
            sorted(found ^ want))
    h.check(not os.path.exists("/etc/retimed-x"), "a name became a path")
    return ids, names


def unknown_methods(k):
    for m in ("", "Status", "take.", "take.start ", "rpc.discover",
              "x" * 10000, "take.start\u0000", "\u00e9t\u00e9"):
        if "\u0000" in m:
            k.expect(req(m), -32700, "method with a NUL")
            continue
        e = k.expect(req(m), -32601, "method %.20r" % m)
        h.check(e["data"]["method"] == m, "data.method %.60r" % e["data"])


def wrong_types(k):
    for method, params, field in (
            ("take.start", {"role": 5, "name": "x"}, "role"),
            ("take.start", {"role": "new", "name": True}, "name"),
            ("take.start", {"role": "new", "name": ["x"]}, "name"),
            ("take.start", {"role": "new", "name": "x", "rois": "left"}, "rois"),
            ("take.start", {"role": "new", "name": "x", "rois": [5]}, "rois[0]"),
            ("take.start", {"role": "new", "name": "x",
                            "playback_start_us": 1.5}, "playback_start_us"),
            ("take.start", {"role": "new", "name": "x",
                            "keep_frames": "no"}, "keep_frames"),
            ("take.get", {"id": None}, "id"),
            ("take.get", {"id": "x", "signals": "yes"}, "signals"),
            ("take.rename", {"id": "x", "name": 7}, "name"),
            ("take.save", {"id": 7}, "id"),
            ("take.save", {"id": "x", "force": True}, "force"),
            ("take.import", {"name": "x", "role": "new", "csv": 7}, "csv"),
            ("correspond", {"ref": [1, 2], "new": SIG}, "ref"),
            ("correspond", {"ref": 5, "new": SIG}, "ref"),
            ("correspond", {"ref": SIG, "new": SIG, "column": 5}, "column"),
            ("correspond", {"ref": SIG, "new": SIG, "params": []}, "params"),
            ("correspond", {"ref": {"t": "0,1", "s": [1, 2]}, "new": SIG}, None),
            ("retime", {"ref": SIG, "new": SIG, "curves": "x"}, "curves"),
            ("retime", {"ref": SIG, "new": SIG, "curves": curves([]),
                        "channels": "a"}, "channels"),
            ("subscribe", {"events": "take"}, "events"),
            ("subscribe", {"events": [1]}, "events[0]"),
            ("subscribe", {"events": ["signal"], "signal_rate_hz": "9"},
             "signal_rate_hz"),
            ("camera.set", {"exposure_max_100us": "100"}, "exposure_max_100us"),
            ("camera.set", {"focus_lock": 1}, "focus_lock"),
            ("hello", {"protocol": "1"}, "protocol"),
            ("hello", {"protocol": 1.5}, "protocol"),
            ("hello", {"client": 5}, "client")):
        k.expect(req(method, params), -32602,
                 "%s %s" % (method, json.dumps(params)[:60]), field=field)


def during_take(d, k):
    w = h.raw_socket(d.sock)
    wb = [b""]
    h.rpc(w, req("subscribe", {"events": ["take"]}), wb)
    take = k.result(req("take.start", {"role": "reference", "name": "rec"}),
                    "take.start")["take"]
    tid = take["id"]
    e = k.expect(req("take.start", {"role": "new", "name": "again"}), -32000,
                 "take.start while recording")
    h.check(e["data"]["recording"]["id"] == tid, "busy data %r" % e["data"])
    e = k.expect(req("take.delete", {"id": tid}), -32000,
                 "take.delete of the recording take")
    e = k.expect(req("camera.set", {"exposure_max_100us": 100}), -32000,
                 "camera.set while recording")
    # Every method naming the recording take says it is busy recording,
    # with its metadata, as take.delete does (take.list and status list it).
    for line, what in ((req("take.get", {"id": tid}), "take.get"),
                       (req("take.export", {"id": tid}), "take.export"),
                       (req("take.rename", {"id": tid, "name": "n"}),
                        "take.rename"),
                       (req("take.save", {"id": tid}), "take.save"),
                       (req("correspond", {"ref": tid, "new": SIG}),
                        "correspond")):
        e = k.expect(line, -32000, what + " of the recording take")
        h.check(e["data"]["recording"]["id"] == tid,
                "%s busy data %r" % (what, e["data"]))
    listed = k.result(req("take.list"), "take.list")["takes"]
    h.check(listed[-1]["id"] == tid and listed[-1]["state"] == "recording",
            "take.list while recording: %r" % listed[-1])
    st = k.result(req("status"), "status")
    h.check(st["recording"]["id"] == tid, "status.recording %r" % st)
    csv = "t,s\n" + "".join("%.6f,%r\n" % (t, v)
                              for t, v in zip(SIGI["t"], SIGI["s"]))
    imp = k.result(req("take.import", {"name": "during", "role": "new",
                                       "csv": csv}),
                   "take.import while recording")["take"]
    k.result(req("correspond", {"ref": imp["id"], "new": SIGI}),
             "correspond while recording")
    # Hostile lines on the recording's own connection do not end it.
    k.expect(b"{bad", -32700, "a parse error while recording")
    k.expect(req("take.stop", {"now": True}), -32602,
             "take.stop with a param", field="now")
    time.sleep(0.5)
    stop = k.result(req("take.stop"), "take.stop")["take"]
    h.check(stop["id"] == tid and stop["state"] == "saved" and
            stop["n_samples"] > 20, "take.stop: %r" % stop)
    k.expect(req("take.stop"), -32008, "a second take.stop")
    # An empty take: stopped before its second sample (its t = 0 is 5 s
    # ahead, so however slow this machine is, no sample is in it).
    short = k.result(req("take.start", {
        "role": "new", "name": "empty",
        "playback_start_us": h.now_us() + 5000000}),
        "take.start (empty)")["take"]
    e = k.expect(req("take.stop"), -32003, "a take with < 2 samples")
    h.check(e["data"]["take"]["id"] == short["id"], "-32003 data %r" % e)
    ids = [t["id"] for t in k.result(req("take.list"), "list")["takes"]]
    h.check(short["id"] not in ids and
            not os.path.exists(os.path.join(d.state, "takes", short["id"])),
            "the empty take was kept")
    states = []
    w.settimeout(2)
    while True:
        try:
            line = h.read_line(w, wb)
        except OSError:
            break
        if not line:
            break
        m = json.loads(line)
        if m.get("method") == "event.take":
            states.append((m["params"]["take"]["id"], m["params"]["state"]))
        if (short["id"], "stopped") in states:
            break
    w.close()
    h.check([x for x in states if x[0] == tid] ==
            [(tid, "started"), (tid, "stopped"), (tid, "saved")] and
            (imp["id"], "imported") in states and
            [x for x in states if x[0] == short["id"]] ==
            [(short["id"], "started"), (short["id"], "stopped")],
            "events %r" % states)
    return tid


def silent_clients(d):
    """Clients that connect and never send, or stop mid-line: nothing is
    executed, nobody waits for them, the daemon closes nothing it should
    keep."""
    idle = [h.raw_socket(d.sock) for _ in range(3)]
    half = h.raw_socket(d.sock)
    half.sendall(b'{"jsonrpc":"2.0","id":1,"method":"take.start","params":'
                 b'{"role":"new","name":"half"')
    gone = h.raw_socket(d.sock)
    gone.sendall(b'{"jsonrpc":"2.0","id":1,"method":"take.start","params":'
                 b'{"role":"new","name":"gone"}}')     # no LF, then EOF
    gone.shutdown(1)
    h.check(gone.recv(100) == b"", "a partial line at EOF was answered")
    gone.close()
    time.sleep(1.0)
    c = d.client(timeout=5)
    st = c.status()
    h.check(st["recording"] is None, "a partial line was executed: %r" % st)
    h.check(st["clients"] >= 5, "idle clients dropped: %r" % st["clients"])
    # The rest of the line arrives: now it runs.
    half.sendall(b"}}\n")
    r = json.loads(h.read_line(half))
    h.check(r["result"]["take"]["name"] == "half", "completed line %r" % r)
    time.sleep(0.3)
    c.take_stop()
    for s in idle + [half]:
        s.close()
    c.close()


def main(tmp):
    d = h.Daemon(tmp, source=REF, loop=1).start()
    w = h.Watcher(d, min_calls=20)
    k = Conn(d)
    past_limits(k)
    nesting(k)
    huge_numbers(k)
    non_finite(k)
    duplicates(k)
    empty_inputs(k)
    ids, names = paths(d, k)
    unknown_methods(k)
    wrong_types(k)
    tid = during_take(d, k)
    silent_clients(d)
    calls, worst = w.done()
    k.close()
    h.check(d.alive(), "retimed died")
    before = {t["id"]: t["name"] for t in d.client().take_list()}
    h.check(d.stop() == 0, "retimed did not exit 0")
    d2 = h.Daemon(tmp, name="retimed-after").start()
    after = {t["id"]: t["name"] for t in d2.client().take_list()}
    h.check(after == before and tid in after and after[ids[0]] == "../../y"
            and after[ids[1]] == names[1], "after restart: %r vs %r" %
            (after, before))
    h.check(d2.stop() == 0, "exit status after restart")
    print("test_hostile: %d hostile requests, each answered as documented "
          "with the connection still usable; the other client got %d "
          "answers, the slowest in %.0f ms" % (k.n, calls, worst * 1000))


if __name__ == "__main__":
    h.run(main, limit_s=120)
