"""Trust boundaries of the daemon (issue 14): the state directory is the
daemon's, takes have owners, and take.import opens a path with the
client's rights. Runs as root (CI and the developers' machines are); the
other user is 'nobody' (uid/gid 65534), a client run in a child process
that setuid()s before connecting.

1. A state directory another user made (0777, uid 65534: README's old
   /tmp example as an attacker would leave it) is refused at start, with
   the owner in the message; so are a group-writable one, one that is a
   symlink, and one whose parent anyone may rename entries in.
2. A meta.json.tmp planted as a symlink in a take directory (by root
   here: nobody else can write there any more) is not written through on
   take.rename: the target keeps its bytes, the rename succeeds.
3. Ownership: nobody's take may be renamed and deleted by nobody and by
   root; root's take may not be renamed, deleted or stopped by nobody
   (-32011, data.owner_uid), until nobody is in [server] admin_group.
4. take.import {path}: a root-only file (0600, a line like /etc/shadow's)
   reached through a symlink in nobody's directory is refused for nobody
   with no byte of it in the error; the same for a FIFO (refused at
   once, not waited on); root imports the file; nobody imports its own.
"""

import json
import os
import shutil
import socket
import stat
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness as h  # noqa: E402

NOBODY = 65534
SECRET = "root:$y$j9T$SECRETHASH:20228:0:99999:7:::"
CSV = "t,s\n" + "".join("%.6f,%s\n" % (i / 60, 1.0 if i in (30, 90) else 0.0)
                        for i in range(150))


def start_fails(tmp, state, why):
    """retimed on state must exit at start, its log naming why."""
    log = os.path.join(tmp, "refused.log")
    with open(log, "wb") as f:
        p = subprocess.run([h.RETIMED, "-s", state, "-S",
                            os.path.join(tmp, "refused.sock"), "--config",
                            os.devnull, "-d", "none"], stdout=f, stderr=f,
                           stdin=subprocess.DEVNULL, timeout=30)
    text = open(log, errors="replace").read()
    h.check(p.returncode != 0, "retimed started on %s: %s" % (state, text))
    h.check(why in text, "refusal of %s does not say %r: %s" % (state, why, text))
    first = [ln for ln in text.splitlines() if why in ln][0]
    print("  refused %s: %s" % (os.path.basename(state), first[:200]))


def state_dirs(tmp):
    evil = os.path.join(tmp, "evil-state")
    os.mkdir(evil)
    os.chmod(evil, 0o777)
    os.chown(evil, NOBODY, NOBODY)
    start_fails(tmp, evil, "owned by uid 65534")
    loose = os.path.join(tmp, "loose-state")
    os.mkdir(loose)
    os.chmod(loose, 0o770)
    start_fails(tmp, loose, "writable by its group or by others")
    real = os.path.join(tmp, "real-state")
    os.mkdir(real, 0o750)
    link = os.path.join(tmp, "link-state")
    os.symlink(real, link)
    start_fails(tmp, link, "a symlink or not a directory")
    open_parent = os.path.join(tmp, "open-parent")
    os.mkdir(open_parent)
    os.chmod(open_parent, 0o777)
    start_fails(tmp, os.path.join(open_parent, "state"), "is writable by others and not sticky")
    # A sticky world-writable parent (/tmp's mode) is fine.
    sticky = os.path.join(tmp, "sticky")
    os.mkdir(sticky)
    os.chmod(sticky, 0o1777)
    d = h.Daemon(tmp, name="sticky")
    d.state = os.path.join(sticky, "state")
    d.sock = os.path.join(tmp, "sticky.sock")
    d.start()
    d.stop()


def planted_symlink(c, d, tmp):
    victim = os.path.join(tmp, "victim")
    with open(victim, "w") as f:
        f.write("precious\n")
    t = c.take_import("planted", "reference", csv=CSV)
    tdir = os.path.join(d.state, "takes", t["id"])
    os.symlink(victim, os.path.join(tdir, "meta.json.tmp"))
    r = c.take_rename(t["id"], "renamed")
    h.check(r["name"] == "renamed", "rename: %r" % r)
    h.check(open(victim).read() == "precious\n", "the victim was written through the symlink")
    meta = json.load(open(os.path.join(tdir, "meta.json")))
    h.check(meta["name"] == "renamed" and not os.path.islink(os.path.join(tdir, "meta.json")),
            "meta.json after the rename: %r" % meta.get("name"))
    print("  planted meta.json.tmp symlink: not followed, victim intact")


AS_NOBODY = r'''
import json, os, sys
sys.path.insert(0, sys.argv[2])
os.setgroups([])
os.setgid(65534)
os.setuid(65534)
import retimed_client
c = retimed_client.Client(sys.argv[1], timeout=30)
out = []
for line in sys.stdin:
    method, params = json.loads(line)
    try:
        out.append({"result": c.call(method, params)})
    except retimed_client.RPCError as e:
        out.append({"code": e.code, "message": str(e), "data": e.data})
print(json.dumps(out))
'''


def client_copy(tmp):
    """The Python client where nobody can read it (the checkout may be
    under a directory only root enters)."""
    dst = os.path.join(tmp, "pyclient")
    if not os.path.exists(dst):
        shutil.copytree(os.path.join(h.ROOT, "client", "python", "retimed_client"),
                        os.path.join(dst, "retimed_client"))
        for root, dirs, files in os.walk(dst):
            os.chmod(root, 0o755)
            for f in files:
                os.chmod(os.path.join(root, f), 0o644)
    return dst


# Debian's interpreter: one installed for root alone (pyenv under /root)
# cannot start as nobody.
PYTHON = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable


def as_nobody(sock, calls):
    """Runs calls [(method, params)] as uid 65534; their replies."""
    p = subprocess.run([PYTHON, "-c", AS_NOBODY, sock, client_copy(os.path.dirname(sock))],
                       input="".join(json.dumps(c) + "\n" for c in calls),
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       text=True, timeout=120, cwd="/")
    h.check(p.returncode == 0, "the nobody client failed: %s" % p.stderr)
    return json.loads(p.stdout)


def ownership(tmp):
    cfg = os.path.join(tmp, "trust.conf")
    with open(cfg, "w") as f:
        f.write("[server]\ngroup = nogroup\nmode = 0660\n")
    d = h.Daemon(tmp, name="owners")
    d.sock = os.path.join(tmp, "owners.sock")
    d.state = os.path.join(tmp, "owners-state")
    d.start(cmd=[h.RETIMED, "-s", d.state, "-S", d.sock, "--config", cfg, "-d", "none"])
    c = d.client()
    mine = c.take_import("root's", "reference", csv=CSV)
    h.check(mine.get("owner_uid") == 0, "root's take owner: %r" % mine.get("owner_uid"))
    r = as_nobody(d.sock, [
        ["take.import", {"name": "nobody's", "role": "new", "csv": CSV}],
        ["take.rename", {"id": mine["id"], "name": "stolen"}],
        ["take.delete", {"id": mine["id"]}],
        ["take.get", {"id": mine["id"]}],
    ])
    theirs = r[0]["result"]["take"]
    h.check(theirs["owner_uid"] == NOBODY, "nobody's take owner: %r" % theirs)
    for k, what in ((1, "rename"), (2, "delete")):
        h.check(r[k].get("code") == -32011 and r[k]["data"]["owner_uid"] == 0
                and "only its owner or an admin" in r[k]["message"],
                "nobody may not %s root's take: %r" % (what, r[k]))
    h.check("result" in r[3], "nobody may read root's take: %r" % r[3])
    # Root is an admin: it may rename nobody's take; nobody renames its own.
    h.check(c.take_rename(theirs["id"], "by root")["name"] == "by root", "root renames nobody's")
    r = as_nobody(d.sock, [["take.rename", {"id": theirs["id"], "name": "mine again"}],
                           ["take.delete", {"id": theirs["id"]}]])
    h.check("result" in r[0] and "result" in r[1], "nobody changes its own take: %r" % r)
    print("  ownership: nobody refused on root's take (-32011), allowed on its own")
    import_as_client(c, d, tmp)
    c.close()
    d.stop()
    # In admin_group, nobody may change root's takes.
    with open(cfg, "a") as f:
        f.write("admin_group = nogroup\n")
    d.start(cmd=[h.RETIMED, "-s", d.state, "-S", d.sock, "--config", cfg, "-d", "none"])
    r = as_nobody(d.sock, [["take.rename", {"id": mine["id"], "name": "by an admin"}]])
    h.check("result" in r[0], "an admin_group member renames root's take: %r" % r)
    d.stop()
    print("  admin_group: its members may change anyone's takes")


def import_as_client(c, d, tmp):
    home = os.path.join(tmp, "nobody-home")
    os.mkdir(home, 0o755)
    os.chown(home, NOBODY, NOBODY)
    secret = os.path.join(tmp, "shadow.csv")
    with open(secret, "w") as f:
        f.write(SECRET + "\n")
    os.chmod(secret, 0o600)
    link = os.path.join(home, "shadow.csv")
    os.symlink(secret, link)
    own = os.path.join(home, "own.csv")
    with open(own, "w") as f:
        f.write(CSV)
    os.chown(own, NOBODY, NOBODY)
    os.chmod(own, 0o600)
    fifo = os.path.join(home, "pipe.csv")
    os.mkfifo(fifo)
    os.chown(fifo, NOBODY, NOBODY)
    t0 = time.monotonic()
    r = as_nobody(d.sock, [
        ["take.import", {"name": "shadow", "role": "new", "path": link}],
        ["take.import", {"name": "fifo", "role": "new", "path": fifo}],
        ["take.import", {"name": "own", "role": "new", "path": own}],
    ])
    dt = time.monotonic() - t0
    text = json.dumps(r[0])
    h.check(r[0].get("code") == -32006 and "Permission denied" in text and
            "root:" not in text and "SECRET" not in text,
            "nobody importing a root-only file: %r" % r[0])
    h.check(r[1].get("code") == -32006 and "not a regular file" in json.dumps(r[1]),
            "a FIFO import: %r" % r[1])
    h.check("result" in r[2], "nobody imports its own 0600 file: %r" % r[2])
    h.check(dt < 30, "the imports took %.1f s" % dt)
    # Root may import what root may read (a root-only CSV).
    root_csv = os.path.join(tmp, "root-only.csv")
    with open(root_csv, "w") as f:
        f.write(CSV)
    os.chmod(root_csv, 0o600)
    t = c.take_import("root reads", "new", path=root_csv)
    h.check(t["n_samples"] == 150 and t["owner_uid"] == 0, "root's import: %r" % t)
    print("  take.import as the client: root-only file refused for nobody (no content "
          "in the error), FIFO refused, own file imported, %.2f s" % dt)


def main(tmp):
    os.chmod(tmp, 0o711)    # nobody reaches the sockets inside
    state_dirs(tmp)
    d = h.Daemon(tmp).start()
    c = d.client()
    planted_symlink(c, d, tmp)
    t = c.take_import("meta link", "reference", csv=CSV)
    c.close()
    d.stop()
    # A meta.json that became a symlink is not read at start: the take is
    # skipped, saying why.
    meta = os.path.join(d.state, "takes", t["id"], "meta.json")
    os.rename(meta, meta + ".real")
    os.symlink(meta + ".real", meta)
    d.start()
    c = d.client()
    h.check(t["id"] not in [x["id"] for x in c.take_list()], "a symlinked meta.json was read")
    c.close()
    d.stop()
    h.check("a symlink, not our file" in open(d.log).read(), "no word of the symlinked meta.json")
    print("  a symlinked meta.json: the take skipped at start, logged")
    ownership(tmp)


if __name__ == "__main__":
    h.run(main)
