"""Linear bearings tabulated over speed (docs/api.md, docs/model.md s2):
"speeds" with each coefficient an array (or a number for every speed), the
coefficients at a run's speed interpolated linearly, the end values outside.

Checked through build/rotor (validate and run):
- the validation's pointers (an unordered speed, a coefficient of the wrong
  length, a negative direct coefficient, a continuation in speed, sweeping a
  tabulated coefficient);
- the canonical form: a number in a table is the array of that number (same
  normalised request, same hash);
- a tabulated model is, at every speed of a sweep, the constant model with
  the table's values there (linear, and PCHIP written out here from the
  method): Campbell and unbalance response at table speeds,
  between them (interpolated) and beyond them (the end value), and a single
  response at an interpolated speed (its static state, natural frequencies
  and orbit).

Stdlib only; prints "N passed, N failed" last.
"""
import copy
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import ROTOR, check, run as run_tests  # noqa: E402

SPEEDS = [0.0, 100.0, 200.0, 300.0]
KXX = [1e6, 2e6, 3e6, 4e6]
KYY = [0.8e6, 1.6e6, 2.4e6, 3.2e6]
CXX = [300.0, 250.0, 200.0, 150.0]
KXY = [0.0, 1e5, 2e5, 3e5]


def rotor(cmd, req):
    with tempfile.TemporaryDirectory() as d:
        src, out = os.path.join(d, "req.json"), os.path.join(d, "out.json")
        with open(src, "w") as f:
            json.dump(req, f)
        args = [ROTOR, cmd, src] + (["-o", out] if cmd == "run" else [])
        p = subprocess.run(args, capture_output=True, timeout=120)
        if cmd == "validate":
            return p.returncode, p.stdout.decode(), p.stderr.decode()
        check(p.returncode == 0, p.stderr.decode())
        with open(out) as f:
            return json.load(f)


def model(bearing):
    els = [{"L": 0.25, "R": 0.025}] * 6
    return {"shaft": {"E": 211e9, "rho": 7810, "elements": els},
            "disks": {"d1": {"node": 3, "m": 32.6, "Id": 0.18, "Ip": 0.33, "e": 1e-5},
                      "d2": {"node": 5, "m": 51.5, "Id": 0.42, "Ip": 0.81}},
            "bearings": {"b1": dict(bearing, type="linear", node=1),
                         "b2": dict(bearing, type="linear", node=7)},
            "damping": {"alpha": 0, "beta": 0}, "g": 9.81}


TABLE = {"speeds": SPEEDS, "kxx": KXX, "kyy": KYY, "cxx": CXX, "cyy": CXX, "kxy": KXY,
         "kyx": [-k for k in KXY]}


def interp(xs, ys, x):
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    i = max(j for j in range(len(xs) - 1) if xs[j] <= x)
    u = (x - xs[i]) / (xs[i + 1] - xs[i])
    return ys[i] + u * (ys[i + 1] - ys[i])


def pchip(xs, ys, x):
    """Fritsch-Carlson monotone cubic (the derivatives of scipy's
    PchipInterpolator), written from the method, end values outside."""
    n = len(xs)
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    h = [xs[i + 1] - xs[i] for i in range(n - 1)]
    m = [(ys[i + 1] - ys[i]) / h[i] for i in range(n - 1)]
    sgn = lambda v: (v > 0) - (v < 0)

    def end(h0, h1, m0, m1):
        d = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
        if sgn(d) != sgn(m0):
            return 0.0
        if sgn(m0) != sgn(m1) and abs(d) > 3 * abs(m0):
            return 3 * m0
        return d

    if n == 2:
        d = [m[0], m[0]]
    else:
        d = [end(h[0], h[1], m[0], m[1])]
        for k in range(1, n - 1):
            if m[k - 1] == 0 or m[k] == 0 or sgn(m[k - 1]) != sgn(m[k]):
                d.append(0.0)
            else:
                w1, w2 = 2 * h[k] + h[k - 1], h[k] + 2 * h[k - 1]
                d.append((w1 + w2) / (w1 / m[k - 1] + w2 / m[k]))
        d.append(end(h[-1], h[-2], m[-1], m[-2]))
    i = max(j for j in range(n - 1) if xs[j] <= x)
    t = (x - xs[i]) / h[i]
    return ((2 * t ** 3 - 3 * t ** 2 + 1) * ys[i] + (t ** 3 - 2 * t ** 2 + t) * h[i] * d[i] +
            (3 * t ** 2 - 2 * t ** 3) * ys[i + 1] + (t ** 3 - t ** 2) * h[i] * d[i + 1])


def constant_at(speed, table=TABLE, how=interp):
    b = {k: how(table["speeds"], table[k], speed) for k in ("kxx", "kyy", "cxx", "cyy", "kxy",
                                                             "kyx")}
    return model(b)


def errors(req):
    rc, out, err = rotor("validate", req)
    check(rc != 0, "accepted: %s" % req)
    return {e["pointer"]: e["message"] for e in json.loads(err)["errors"]}


def test_validation_pointers():
    cases = [
        (dict(TABLE, speeds=[0, 200, 100, 300]), "/model/bearings/b1/speeds/2", "above"),
        (dict(TABLE, kxx=[1e6, 2e6, 3e6]), "/model/bearings/b1/kxx", "array of 4"),
        (dict(TABLE, kyy=[1e6, -1, 3e6, 4e6]), "/model/bearings/b1/kyy/1", ">= 0"),
        (dict(TABLE, cxx="x"), "/model/bearings/b1/cxx", "array of 4"),
        (dict(TABLE, speeds=[]), "/model/bearings/b1/speeds", "1..32"),
        (dict(TABLE, speeds=list(range(33)), kxx=1e6, kyy=1e6, cxx=0, cyy=0, kxy=0, kyx=0),
         "/model/bearings/b1/speeds", "1..32"),
        ({k: v for k, v in TABLE.items() if k != "kyy"}, "/model/bearings/b1/kyy", "required"),
    ]
    for b, ptr, word in cases:
        e = errors({"analysis": "campbell", "preset": "none", "model": model(b)})
        check(ptr in e and word in e[ptr], (ptr, e))
    e = errors({"analysis": "campbell", "preset": "none",
                "model": model({"kxx": 1e6, "kyy": 1e6, "cxx": 0, "cyy": 0,
                                "interpolation": "pchip"})})
    check("speeds" in e.get("/model/bearings/b1/interpolation", ""), e)
    e = errors({"analysis": "campbell", "preset": "none",
                "model": model(dict(TABLE, interpolation="cubic"))})
    check("/model/bearings/b1/interpolation" in e, e)
    # a continuation in speed keeps one model; a tabulated coefficient is
    # no sweep parameter
    e = errors({"analysis": "continuation", "preset": "none", "model": model(TABLE),
                "speed": 150, "sweep": {"param": "speed", "to": 250}})
    check("/sweep/param" in e and "tabulated" in e["/sweep/param"], e)
    e = errors({"analysis": "bifurcation", "preset": "none", "model": model(TABLE),
                "sweep": {"param": "bearings.b1.kxx", "values": [1e6, 2e6]}})
    check("/sweep/param" in e, e)
    e = errors({"analysis": "bifurcation", "preset": "none", "model": model(TABLE),
                "sweep": {"param": "kxx", "values": [1e6, 2e6]}})
    check("/sweep/param" in e and "tabulated" in e["/sweep/param"], e)


def test_canonical_form():
    # a number in a table is that number at every speed
    a = dict(TABLE, cxx=200.0, kyx=0.0)
    b = dict(TABLE, cxx=[200.0] * 4, kyx=[0.0] * 4)
    req = {"analysis": "campbell", "preset": "none", "sweep": {"param": "speed", "values": [0]}}
    ra = rotor("run", dict(req, model=model(a)))
    rb = rotor("run", dict(req, model=model(b)))
    check(ra["request_hash"] == rb["request_hash"], (ra["request_hash"], rb["request_hash"]))
    nb = ra["request"]["model"]["bearings"]["b1"]
    check(nb["speeds"] == SPEEDS and nb["cxx"] == [200.0] * 4 and nb["kxx"] == KXX, nb)
    rc, out, err = rotor("validate", dict(req, model=model(a)))
    check(rc == 0, err)
    # the normalised request is a request: it validates to itself
    again = json.loads(out[:out.rindex("}") + 1])
    rc2, out2, err2 = rotor("validate", again)
    check(rc2 == 0 and out2 == out, err2)


def test_a_table_over_another_shafts_speed():
    """speeds_of: the table's speeds are a named shaft's (|speed_ratio| x
    the reference speed): twin-spool's bearing3 sits on hp (ratio 1.3), so
    at a reference speed of 100 rad/s its table is read at 130, and the
    unbalance response equals that of the constant bearing with the
    table's values there; without speeds_of it is read at 100."""
    def brg(b):
        return {"model": {"bearings": {"bearing3": dict(b, type="linear")}}}
    base = {"analysis": "unbalance_response", "preset": "twin-spool",
            "sweep": {"param": "speed", "values": [100, 250]},
            "output": {"nodes": ["bearing3"]}}
    # twin-spool's own bearing3 is 1e8 N/m: a table about it
    hp = {k: ([100 * v for v in TABLE[k]] if k.startswith("k") else TABLE[k]) for k in TABLE}
    table = dict(hp, speeds_of="hp")
    got = rotor("run", dict(base, **brg(table)))
    nb = got["request"]["model"]["bearings"]["bearing3"]
    check(nb["speeds_of"] == "hp" and nb["speeds"] == SPEEDS, nb)
    same = True
    for i, w in enumerate((100, 250)):
        const = {k: interp(SPEEDS, hp[k], 1.3 * w) for k in ("kxx", "kyy", "cxx", "cyy",
                                                               "kxy", "kyx")}
        ref = rotor("run", dict(base, sweep={"param": "speed", "values": [w]}, **brg(const)))
        a = got["unbalance_response"]["lines"][0]["nodes"][0]
        b = ref["unbalance_response"]["lines"][0]["nodes"][0]
        same &= a["x_amp"][i] == b["x_amp"][0] and a["y_phase"][i] == b["y_phase"][0]
    check(same, "hp's table not read at 1.3 x the reference speed")
    plain = rotor("run", dict(base, **brg(hp)))
    check(plain["unbalance_response"]["lines"][0]["nodes"][0]["x_amp"] !=
          got["unbalance_response"]["lines"][0]["nodes"][0]["x_amp"], "speeds_of had no effect")
    check("speeds_of" not in plain["request"]["model"]["bearings"]["bearing3"], plain["request"])
    e = errors(dict(base, **brg(dict(hp, speeds_of="ip"))))
    check("shaft" in e.get("/model/bearings/bearing3/speeds_of", ""), e)
    e = errors(dict(base, **brg({"kxx": 1e6, "kyy": 1e6, "cxx": 0, "cyy": 0, "speeds_of": "hp"})))
    check("speeds" in e.get("/model/bearings/bearing3/speeds_of", ""), e)


def close(a, b, rel):
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-300)


def test_sweeps_take_the_table_at_each_speed():
    # table speeds, between them (interpolated), beyond them (the end value)
    speeds = [0.0, 100.0, 150.0, 300.0, 400.0]
    tab = rotor("run", {"analysis": "campbell", "preset": "none", "model": model(TABLE),
                        "sweep": {"param": "speed", "values": speeds}})["campbell"]
    worst = 0
    for i, w in enumerate(speeds):
        ref = rotor("run", {"analysis": "campbell", "preset": "none", "model": constant_at(w),
                            "sweep": {"param": "speed", "values": [w]}})["campbell"]
        f = sorted(m["freq"][i] for m in tab["modes"] if m["freq"][i] is not None)
        g = sorted(m["freq"][0] for m in ref["modes"] if m["freq"][0] is not None)
        check(len(f) == len(g), (w, f, g))
        for x, y in zip(f, g):
            worst = max(worst, abs(x - y) / y)
    print("measured: Campbell of the tabulated bearings vs the constant ones at 0, 100, "
          "150, 300, 400 rad/s: largest relative difference %.1e" % worst)
    check(worst <= 1e-12, worst)
    # the unbalance response: the same at 150 (interpolated) and 400 (clamped)
    for w in (150.0, 400.0):
        u = rotor("run", {"analysis": "unbalance_response", "preset": "none",
                          "model": model(TABLE), "sweep": {"param": "speed", "values": [50, w]}})
        v = rotor("run", {"analysis": "unbalance_response", "preset": "none",
                          "model": constant_at(w), "sweep": {"param": "speed", "values": [w]}})
        a = u["unbalance_response"]["lines"][0]["nodes"][0]
        b = v["unbalance_response"]["lines"][0]["nodes"][0]
        for key in ("x_amp", "y_amp", "x_phase", "y_phase"):
            check(close(a[key][1], b[key][0], 1e-10), (w, key, a[key][1], b[key][0]))


def test_pchip_between_the_table_speeds():
    # a table that is not linear in speed, read by PCHIP: the Campbell roots
    # at speeds between the table's equal the constant model's with the
    # coefficients of the method written out above, and differ from the
    # linear reading's
    t = dict(TABLE, kxx=[1e6, 1.2e6, 3e6, 3.1e6], kyy=[0.8e6, 2e6, 2.2e6, 3.5e6],
             cxx=[300.0, 120.0, 100.0, 90.0], cyy=[300.0, 120.0, 100.0, 90.0],
             interpolation="pchip")
    speeds = [40.0, 150.0, 260.0]
    tab = rotor("run", {"analysis": "campbell", "preset": "none", "model": model(t),
                        "sweep": {"param": "speed", "values": speeds}})["campbell"]
    worst = lin_gap = 0
    for i, w in enumerate(speeds):
        f = sorted(m["freq"][i] for m in tab["modes"] if m["freq"][i] is not None)[:4]
        for how in (pchip, interp):
            ref = rotor("run", {"analysis": "campbell", "preset": "none",
                                "model": constant_at(w, t, how),
                                "sweep": {"param": "speed", "values": [w]}})["campbell"]
            g = sorted(m["freq"][0] for m in ref["modes"] if m["freq"][0] is not None)[:4]
            gap = max(abs(x - y) / y for x, y in zip(f, g))
            if how is pchip:
                worst = max(worst, gap)
            else:
                lin_gap = max(lin_gap, gap)
    print("measured: PCHIP table vs constant models at 40, 150, 260 rad/s: %.1e (the linear "
          "reading differs by %.1e)" % (worst, lin_gap))
    check(worst <= 1e-10, worst)
    check(lin_gap > 1e-4, lin_gap)


def test_response_takes_the_table_at_its_speed():
    base = {"analysis": "response", "preset": "none", "speed": 250,
            "solver": {"transient_revs": 4, "record_revs": 8, "steps_per_rev": 64}}
    a = rotor("run", dict(base, model=model(TABLE)))
    b = rotor("run", dict(base, model=constant_at(250)))
    check(a["model"]["natural_frequencies"] == b["model"]["natural_frequencies"],
          (a["model"]["natural_frequencies"][:3], b["model"]["natural_frequencies"][:3]))
    check(a["model"]["static"] == b["model"]["static"], (a["model"]["static"], b["model"]["static"]))
    oa, ob = a["orbit"][0], b["orbit"][0]
    check(oa["x"] == ob["x"] and oa["y"] == ob["y"], "orbits differ")
    # and differs from the model at another speed (the test can fail)
    c = rotor("run", dict(base, model=constant_at(100)))
    check(c["model"]["natural_frequencies"] != a["model"]["natural_frequencies"], "no effect")


if __name__ == "__main__":
    sys.exit(run_tests([f for n, f in sorted(globals().items())
                        if n.startswith("test_") and callable(f)]))
