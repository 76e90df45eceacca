"""The mode shapes of a Campbell diagram's crossings (docs/api.md,
docs/model.md s10): at each crossing, the x and y phasors of the branch's
eigenvector at every shaft node (campbell.shape_nodes), scaled so that the
largest orbit semi-major axis is 1 and the larger of x, y there is real
and positive, with each node's semi-major axis and whirl index.

Checked through build/rotor run on a uniform steel shaft on near-rigid
isotropic bearings (simply supported, no disk):
- a uniform simply supported Rayleigh beam whirls in sin(j pi z / L)
  whatever its speed (rotary inertia and the gyroscopic couple change the
  frequency, not the shape): the first and second bending crossings, both
  whirl senses, have that shape at the nodes (the second changes sign
  across the middle);
- their speeds are the beam's: forward w^2 = EI k^4 / (rho A - rho I k^2),
  backward w^2 = EI k^4 / (rho A + 3 rho I k^2), k = j pi / L;
- a circular whirl: every node's whirl index is +1 forward, -1 backward,
  and y = -i x (forward) or +i x (backward);
- on the paper rotor a crossing's shape does not depend on the sweep's
  grid, the conical pair's (two ends alike) included;
- the CSV table campbell_shapes holds the document's numbers;
- the rings and casings (campbell.support_nodes, each shape's supports):
  a casing under a squeeze-film damper moves with the ring as its
  equation says, in the shaft nodes' scale.

Stdlib only; prints "N passed, N failed" last.
"""
import json
import math
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import ROTOR, check, rotor_csv, rotor_result, run as run_tests  # noqa: E402

E, RHO, R, L, N = 2.1e11, 7850.0, 0.02, 1.0, 12


def request():
    els = [{"L": L / N, "R": R}] * N
    brg = {"type": "linear", "kxx": 1e12, "kyy": 1e12, "cxx": 0, "cyy": 0}
    return {"analysis": "campbell", "preset": "none",
            "model": {"shaft": {"E": E, "rho": RHO, "elements": els},
                      "bearings": {"b1": dict(brg, node=1), "b2": dict(brg, node=N + 1)},
                      "damping": {"alpha": 0, "beta": 0}, "g": 0},
            "sweep": {"param": "speed", "from": 0, "to": 2600, "step": 100}}


_DOC = {}


def run_doc():
    if "doc" not in _DOC:
        with tempfile.TemporaryDirectory() as d:
            src, out = os.path.join(d, "req.json"), os.path.join(d, "out.json")
            with open(src, "w") as f:
                json.dump(request(), f)
            p = subprocess.run([ROTOR, "run", src, "-o", out], capture_output=True, timeout=120)
            check(p.returncode == 0, p.stderr.decode())
            p2 = subprocess.run([ROTOR, "csv", out, "--table", "campbell_shapes"],
                                capture_output=True, text=True, timeout=60)
            check(p2.returncode == 0, p2.stderr)
            with open(out) as f:
                _DOC["doc"] = json.load(f)
            _DOC["csv"] = p2.stdout
    return _DOC["doc"]


def analytic_speed(j, forward):
    A, I_ = math.pi * R * R, math.pi * R ** 4 / 4
    k = j * math.pi / L
    return math.sqrt(E * I_ * k ** 4 / (RHO * A + (-1 if forward else 3) * RHO * I_ * k * k))


def crossings():
    """The four bending crossings: (j, forward) -> crossing."""
    c = run_doc()["campbell"]
    want = {(j, fw): analytic_speed(j, fw) for j in (1, 2) for fw in (True, False)}
    got = {}
    for key, w in want.items():
        x = min(c["crossings"], key=lambda x: abs(x["speed"] - w))
        check((x["whirl"] == "forward") == key[1], (key, x["whirl"]))
        got[key] = x
    return got, want


def test_bending_crossings_are_the_beams():
    got, want = crossings()
    err = max(abs(got[k]["speed"] / want[k] - 1) for k in want)
    print("measured: bending crossings %s rad/s against %s; largest relative difference %.1e"
          % (", ".join("%.2f" % got[k]["speed"] for k in sorted(want)),
             ", ".join("%.2f" % want[k] for k in sorted(want)), err))
    check(all(got[k]["refined"] for k in want), got)
    check(err <= 1e-4, err)


def test_shapes_are_sines():
    got, _ = crossings()
    nodes = run_doc()["campbell"]["shape_nodes"]
    check(len(nodes) == N + 1 and nodes[0]["z"] == 0 and abs(nodes[-1]["z"] - L) < 1e-12, nodes)
    worst = 0
    for (j, fw), x in got.items():
        sh = x["shape"]
        top = max(sh["major"])
        ref = next(i for i in range(len(nodes)) if sh["major"][i] >= (1 - 1e-6) * top)
        sign = 1 if math.sin(j * math.pi * nodes[ref]["z"] / L) > 0 else -1
        for i, nd in enumerate(nodes):
            s = sign * math.sin(j * math.pi * nd["z"] / L)
            worst = max(worst, abs(sh["x_re"][i] - s), abs(sh["major"][i] - abs(s)),
                        abs(sh["x_im"][i]), abs(sh["y_re"][i]),
                        abs(sh["y_im"][i] - (-s if fw else s)))
            if abs(s) > 0.1:
                check(abs(sh["whirl_index"][i] - (1 if fw else -1)) < 1e-6, (j, fw, sh))
        check(abs(top - 1) < 1e-15 and sh["x_re"][ref] > 0, sh)
    print("measured: four bending shapes against sin(j pi z / L): largest difference %.1e "
          "(of 1)" % worst)
    check(worst <= 1e-4, worst)


def test_shape_is_the_crossings_not_the_grids():
    """The paper rotor (ball bearings at their static tangent, gyroscopic
    disks): each crossing's shape from a 100 rad/s sweep equals the one
    from a sweep of two speeds 0.01 rad/s either side of it, whatever the
    grid, including the conical pair whose two ends are alike (the
    reference node is the first of the largest, not the one rounding
    makes largest)."""
    c = rotor_result({"analysis": "campbell",
                      "sweep": {"param": "speed", "from": 0, "to": 3000, "step": 100}})["campbell"]
    worst = 0
    for x in c["crossings"][:4]:
        v = x["speed"]
        t = rotor_result({"analysis": "campbell",
                          "sweep": {"param": "speed", "values": [v - 0.01, v + 0.01]}})["campbell"]
        y = min(t["crossings"], key=lambda q: abs(q["speed"] - v))
        check(abs(y["speed"] / v - 1) < 1e-9 and y["whirl"] == x["whirl"], (x["speed"], y["speed"]))
        worst = max(worst, max(abs(a - b) for k in ("x_re", "x_im", "y_re", "y_im")
                               for a, b in zip(x["shape"][k], y["shape"][k])))
    print("measured: paper rotor, four crossings' shapes from a 100 rad/s grid and a 0.02 rad/s "
          "bracket: largest difference %.1e" % worst)
    check(worst <= 1e-8, worst)


def test_csv_table_is_the_document():
    c = run_doc()["campbell"]
    lines = _DOC["csv"].strip().split("\n")
    check(lines[0] == "crossing,speed [rad/s],whirl,shaft,shaft_node,z [m],x_re,x_im,y_re,y_im,"
          "major,whirl_index", lines[0])
    rows = [ln.split(",") for ln in lines[1:]]
    nn = len(c["shape_nodes"])
    check(len(rows) == nn * len(c["crossings"]), (len(rows), nn, len(c["crossings"])))
    for r in rows:
        i, k = int(r[0]), int(r[4]) - 1
        x = c["crossings"][i]
        check(float(r[1]) == x["speed"] and r[2] == x["whirl"] and r[3] == "shaft", r)
        check([float(v) for v in r[6:12]] == [x["shape"][key][k] for key in
                                              ("x_re", "x_im", "y_re", "y_im", "major",
                                               "whirl_index")], r)


# the paper rotor with bearing1's ring on a 2-pi squeeze-film damper housed
# in a casing: at rest the film is a linear damper C_f = pi mu R L^3 / c^3
# (docs/supports.md s1) in parallel with the centring spring k_s
SFD = {"R": 0.06477, "L": 0.02286, "c": 7.62e-5, "mu": 0.02797, "cavitation": "full",
       "k": 2.5e7, "housing": "case"}
CASE = {"m": 8.0, "kx": 4e7, "ky": 4e7, "cx": 900.0, "cy": 900.0, "z": 0.1}


def test_supports_move_as_their_equations_say():
    """campbell.support_nodes and each shape's `supports`: the rings and
    casings in the shaft nodes' scale.  The casing's equation in a mode
    of eigenvalue lambda (a 1x crossing: lambda = W (-zeta / sqrt(1 -
    zeta^2) + i)) ties it to the ring:
    (m lambda^2 + (c + C_f) lambda + k + k_s) X_case = (C_f lambda + k_s) X_ring,
    in x and in y; checked at every refined crossing, to 1e-8."""
    req = {"analysis": "campbell", "sweep": {"from": 0, "to": 3000, "step": 100},
           "model": {"casings": {"case": CASE},
                     "bearings": {"bearing1": {"ring": {"sfd": SFD}}}}}
    doc = rotor_result(req)
    c = doc["campbell"]
    sn = c["support_nodes"]
    check([n["node"] for n in sn] == ["bearing1.ring", "bearing2.ring", "case"] and
          sn[0]["ring"] == "bearing1" and sn[2]["casing"] == "case" and sn[2]["z"] == CASE["z"], sn)
    cf = math.pi * SFD["mu"] * SFD["R"] * SFD["L"] ** 3 / SFD["c"] ** 3
    worst, n = 0.0, 0
    for x in c["crossings"]:
        if not x["refined"]:
            continue
        sup = x["shape"]["supports"]
        w, z = x["speed"], x["zeta"]
        lam = w * complex(-z / math.sqrt(1 - z * z), 1)
        for a in ("x", "y"):
            ring = complex(sup[a + "_re"][0], sup[a + "_im"][0])
            case = complex(sup[a + "_re"][2], sup[a + "_im"][2])
            lhs = (CASE["m"] * lam * lam + (CASE["c" + a] + cf) * lam + CASE["k" + a] + SFD["k"]) * case
            rhs = (cf * lam + SFD["k"]) * ring
            worst = max(worst, abs(lhs - rhs) / abs(rhs))
        n += 1
    print("measured: %d refined crossings: the casing's equation against the ring to %.1e "
          "(C_f = %.4g N s/m)" % (n, worst, cf))
    check(n >= 3 and worst < 1e-8, (n, worst))
    # the CSV table campbell_support_shapes holds the same numbers
    rows = rotor_csv(doc, "campbell_support_shapes")
    check(rows[0] == ["crossing", "speed [rad/s]", "whirl", "node", "z [m]", "x_re", "x_im",
                      "y_re", "y_im", "major", "whirl_index"], rows[0])
    want = [(i, k) for i, x in enumerate(c["crossings"]) if "shape" in x for k in range(len(sn))]
    check(len(rows) == 1 + len(want), (len(rows), len(want)))
    for row, (i, k) in zip(rows[1:], want):
        x = c["crossings"][i]
        check(int(row[0]) == i and row[3] == sn[k]["node"] and float(row[4]) == sn[k]["z"] and
              float(row[5]) == x["shape"]["supports"]["x_re"][k] and
              float(row[10]) == x["shape"]["supports"]["whirl_index"][k], (row, i, k))
    # a model without rings or casings has neither
    d = rotor_result(request())["campbell"]
    check("support_nodes" not in d and all("supports" not in x["shape"] for x in d["crossings"]))


if __name__ == "__main__":
    sys.exit(run_tests([f for n, f in sorted(globals().items())
                        if n.startswith("test_") and callable(f)]))
