"""test_amplitude.py: the retime request's amplitude flag (issue 7) on the
real daemon. Two inline signal pairs whose new take's impulses are 2x and
0.5x the reference's, a bouncing-ball curve with contacts on the impulses:
with amplitude the matches carry gains near 2 and 0.5 and the apexes rise
and fall by as much (within 10 %), the contacts stay on the floor; without
it the result is the timing-only retime and carries no gain."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness as h  # noqa: E402

RATE = 60.0
IMPULSES = (1.0, 2.0, 3.0, 4.0)


def take(n, times, amp, seed):
    """A quiet noisy baseline with biphasic spikes (as the real takes)."""
    x = seed
    v = []
    for _ in range(n):
        x = (x * 6364136223846793005 + 1442695040888963407) % 2**64
        v.append(0.2 * ((x >> 11) / 2**53 - 0.5))
    for t in times:
        i = int(round(t * RATE))
        v[i] += amp
        v[i + 1] -= 0.6 * amp
    return {"t": [i / RATE for i in range(n)], "s": v}


def ball():
    keys = []
    for k in range(7):
        t = (1.0 + 0.5 * k) * RATE
        if k % 2:
            hgt = 1.0 + 0.5 * (k // 2)
            keys.append({"t": t, "v": hgt, "interp": "bezier",
                         "hl": [t - 8, hgt], "hr": [t + 8, hgt],
                         "hl_type": "auto_clamped", "hr_type": "auto_clamped"})
        else:
            keys.append({"t": t, "v": 0.0, "interp": "bezier",
                         "hl": [t - 5, 2.0], "hr": [t + 5, 2.0],
                         "hl_type": "vector", "hr_type": "vector"})
    return {"fps": RATE, "curves": [{"name": "location Z", "keys": keys}]}


def values(doc):
    return [k["v"] for k in doc["curves"][0]["keys"]]


def main(tmp):
    d = h.Daemon(tmp).start()
    c = d.client()
    ref = take(330, IMPULSES, 6.0, 1)
    for gain in (2.0, 0.5):
        new = take(360, [t * 1.1 for t in IMPULSES], 6.0 * gain, 2)
        plain = c.retime(ref, new, ball())
        amp = c.retime(ref, new, ball(), amplitude=True)
        h.check(len(amp["matches"]) == 4, "4 matches: %r" % amp["matches"])
        for m in amp["matches"]:
            h.check(abs(m["gain"] / gain - 1) < 0.10,
                    "gain %.3f, expected %.1f" % (m["gain"], gain))
        h.check(all("gain" not in m for m in plain["matches"]),
                "no gain without amplitude")
        vp, va = values(plain), values(amp)
        for k, (p, a) in enumerate(zip(vp, va)):
            if k % 2 == 0:
                h.check(a == 0.0, "contact %d lifted to %r" % (k, a))
            else:
                h.check(abs(a / p / gain - 1) < 0.10,
                        "apex %d: %.3f vs %.3f x %.1f" % (k, a, p, gain))
        print("ok   amplitude x%.1f: gains %s" %
              (gain, ", ".join("%.2f" % m["gain"] for m in amp["matches"])))
    h.expect_error(h.retimed_client.InvalidParams, c.retime, ref, ref,
                   ball(), amplitude="yes")
    c.close()
    d.stop()
    print("amplitude: ok")


if __name__ == "__main__":
    h.run(main, limit_s=120)
