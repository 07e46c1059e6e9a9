"""test_camera.py: the camera's health through the protocol: the virtual
camera (named by a /dev/v4l/by-id link) is unplugged in the middle of a
take and comes back under another node: subscribers get event.health
unplugged then replugged, the take is saved as far as it went and marked
interrupted, take.stop answers -32009 once with it (then -32008), and a
take after the replug records normally. camera.get/set answer the
controls read back from the device (the daemon's defaults: manual
exposure at what auto exposure had chosen, 156, under the 160 cap; focus
locked), and after camera.set what the device then holds (the exposure
clamped to a lower cap; auto exposure and autofocus on); without a camera
camera.get is -32002; ROIs by name and by rectangle give their columns; a
take still recording at SIGTERM is saved."""

import os
import time

import harness as h
from retimed_client import (CameraUnavailable, Interrupted, InvalidParams,
                            NotRecording)

BYID = "usb-vv4l2-test-cam"


def wait_event(c, method, pred, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        e = c.next_event(deadline - time.monotonic())
        if e and e.method == method and pred(e.params):
            return e.params
    raise h.Failure("no %s in %.0f s" % (method, timeout))


def main(tmp):
    d = h.Daemon(tmp, source=os.path.join(h.DEMO, "ref.rtv"), loop=1,
                 args=["-d", "/dev/v4l/by-id/" + BYID],
                 env={"RT_VV4L2_BYID": BYID, "RT_VV4L2_UNPLUG_AT": "150",
                      "RT_VV4L2_REPLUG_MS": "1000"}).start()
    c = d.client()
    w = d.client()
    w.subscribe(["take", "health"])
    ctl = c.camera_get()
    h.check(ctl["read_back"] and ctl["auto_exposure_off"] is True and
            ctl["focus_lock"] is True and ctl["exposure_100us"] == 156 and
            ctl["exposure_max_100us"] == 160 and
            ctl["exposure_auto_priority"] is None and
            ctl["requested"] == {"auto_exposure_off": True,
                                 "exposure_max_100us": 160,
                                 "focus_lock": True}, "camera.get %r" % ctl)
    take = c.take_start("reference", "cut", rois=[
        "left", {"name": "hand", "x": 0.5, "y": 0.2, "w": 0.3, "h": 0.4}])
    h.check(take["columns"][-3:] == ["s_mag_hand", "s_vy_hand", "s_vx_hand"],
            "ROI columns %r" % take["columns"])
    wait_event(w, "event.health", lambda p: p["reason"] == "unplugged", 10)
    cut = wait_event(w, "event.take", lambda p: p["state"] == "interrupted", 10)
    h.check(cut["take"]["interrupted"] and cut["take"]["n_samples"] > 20,
            "interrupted take %r" % cut["take"])
    e = h.expect_error(Interrupted, c.take_stop)
    h.check(e.data["take"]["id"] == take["id"], "-32009 data %r" % e.data)
    h.expect_error(NotRecording, c.take_stop)
    listed = {t["id"]: t for t in c.take_list()}
    h.check(listed[take["id"]]["interrupted"] and
            listed[take["id"]]["state"] == "interrupted", "listed %r" % listed)
    back = wait_event(w, "event.health", lambda p: p["reason"] == "replugged", 10)
    h.check(back["camera"]["state"] == "streaming", "after replug %r" % back)
    h.expect_error(InvalidParams, c.take_start, "new", "x", rois=["nope"])
    c.take_start("new", "after", frame_at_t0=1)
    time.sleep(0.8)
    after = c.take_stop()
    h.check(after["state"] == "saved" and after["n_samples"] > 20 and
            not after["interrupted"], "take after replug %r" % after)
    got = c.camera_set(exposure_max_100us=100)
    h.check(got["read_back"] and got["exposure_max_100us"] == 100 and
            got["exposure_100us"] == 100 and got["auto_exposure_off"],
            "camera.set %r" % got)
    h.check(c.camera_get() == got, "camera.get after camera.set")
    got = c.camera_set(auto_exposure_off=False, focus_lock=False)
    h.check(got["read_back"] and got["auto_exposure_off"] is False and
            got["focus_lock"] is False and
            got["requested"]["exposure_max_100us"] == 100,
            "camera.set auto %r" % got)
    time.sleep(0.5)
    h.check(c.status()["camera"]["state"] == "streaming", "after camera.set")
    # SIGTERM while a take records: it is saved before the daemon exits.
    last = c.take_start("new", "at exit")
    time.sleep(0.5)
    h.check(d.stop() == 0, "exit status")
    d2 = h.Daemon(tmp, name="retimed-after").start()
    h.expect_error(CameraUnavailable, d2.client().camera_get)
    kept = {t["id"]: t for t in d2.client().take_list()}
    h.check(last["id"] in kept and kept[last["id"]]["state"] == "saved" and
            kept[last["id"]]["n_samples"] > 10, "take at exit: %r" %
            kept.get(last["id"]))
    h.check(d2.stop() == 0, "exit status")


if __name__ == "__main__":
    h.run(main, limit_s=60)
