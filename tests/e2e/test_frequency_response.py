"""The frequency response (analysis frequency_response, docs/api.md,
docs/model.md s10): the receptances x/F and y/F of the output nodes to a
unit harmonic force F cos(w t) at sweep.input, over the excitation
frequency w, the rotor linearised at the run speed as for the Campbell
diagram: (K - w^2 M + i w (C + Omega G + C_B)) H = e_input.

Checked through build/rotor run:
- a Jeffcott rotor at rest against the single-DOF receptance
  1 / (K - w^2 M + i w C), amplitude and phase;
- superposition against the unbalance response (another code path, its own
  force builder): the paper rotor's unbalance phasors at W are
  sum m e W^2 e^{i phi} (H_x - i H_y) of the frequency responses at speed W
  and frequency W to forces at each unbalanced disk, linearised about the
  rest and about the operating point in a pull-up; on the twin-spool rig
  each excitation line (1x, 1.3x) at its own frequency;
- reciprocity (Maxwell-Betti): at rest the transfer from disk1.x to
  disk2.y equals the one from disk2.y to disk1.x; spinning, the gyroscopic
  term breaks it;
- the resonance peaks of each receptance (x_peaks, y_peaks): a Jeffcott
  rotor's against the single-DOF |H|'s maximum, half-power frequencies and
  Q; on the paper rotor each refined on the component it reports;
- errors with their pointers, speed 0 allowed; the CSV tables hold the
  document's numbers.

Stdlib only; prints "N passed, N failed" last.
"""
import cmath
import json
import math
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import ROTOR, check, golden_max, rotor_result, rotor_validate, run as run_tests  # noqa: E402,E501

E, RHO, R, L = 2.1e14, 1.0, 0.05, 0.5   # a shaft 1000x steel's stiffness, nearly massless
MD, K_B, C_B = 20.0, 1e6, 600.0
MASS = MD + RHO * math.pi * R * R * L


def jeffcott():
    brg = {"type": "linear", "kxx": K_B, "kyy": K_B, "cxx": C_B, "cyy": C_B}
    return {"shaft": {"E": E, "rho": RHO, "elements": [{"L": L / 2, "R": R}] * 2},
            "disks": {"d": {"node": 2, "m": MD, "Id": 0.1, "Ip": 0.2}},
            "bearings": {"b1": dict(brg, node=1), "b2": dict(brg, node=3)},
            "damping": {"alpha": 0, "beta": 0}, "g": 0}


def frf(req):
    return rotor_result(dict({"analysis": "frequency_response"}, **req))["frequency_response"]


def phasor(node, key, i):
    return node[key + "_amp"][i] * cmath.exp(1j * node[key + "_phase"][i])


def test_jeffcott_receptance_is_the_single_dof_one():
    ws = [0, 50, 150, 300, 316, 330, 600]
    fr = frf({"preset": "none", "model": jeffcott(), "speed": 0,
              "sweep": {"values": ws, "input": "d.x"}, "output": {"nodes": ["d"]}})
    nd = fr["nodes"][0]
    worst = 0
    # the bearings (2k + 2 i w c) in series with the shaft's bending
    # stiffness at mid-span, 48 E I / L^3 (it shifts the resonance by 5e-6)
    ks = 48 * E * (math.pi * R ** 4 / 4) / L ** 3
    for i, w in enumerate(ws):
        support = 1 / (1 / complex(2 * K_B, 2 * C_B * w) + 1 / ks)
        h = 1 / (support - MASS * w * w)
        worst = max(worst, abs(phasor(nd, "x", i) / h - 1))
        check(nd["y_amp"][i] <= 1e-12 * nd["x_amp"][i], (w, nd["y_amp"][i]))
    print("measured: Jeffcott receptance at rest against the single-DOF 1 / (Z - w^2 M), Z the "
          "bearings in series with the shaft, at 0..600 rad/s through resonance: largest "
          "relative difference %.1e" % worst)
    check(worst <= 1e-6, worst)
    check(fr["speed"] == 0 and fr["input"] == "d.x" and fr["param"] == "frequency", fr)


def jeffcott_h(w):
    """The single-DOF receptance of the Jeffcott rotor: the bearings
    (2k + 2 i w c) in series with the shaft's mid-span stiffness 48 E I / L^3."""
    ks = 48 * E * (math.pi * R ** 4 / 4) / L ** 3
    support = 1 / (1 / complex(2 * K_B, 2 * C_B * w) + 1 / ks)
    return 1 / (support - MASS * w * w)


def bisect(f, a, b):
    fa = f(a)
    for _ in range(200):
        m = (a + b) / 2
        if (f(m) > 0) == (fa > 0):
            a, fa = m, f(m)
        else:
            b = m
    return (a + b) / 2


def test_peaks_are_the_single_dof_ones():
    """The receptance's resonance peak (x_peaks): the single-DOF |H|'s
    maximum, its half-power frequencies and Q = w / (w2 - w1), found here
    by a golden-section search and bisection; y, uncoupled at rest, has
    none.  The grid (10 rad/s) alone would be 3 rad/s off."""
    fr = frf({"preset": "none", "model": jeffcott(), "speed": 0,
              "sweep": {"from": 0, "to": 600, "step": 10, "input": "d.x"},
              "output": {"nodes": ["d"]}})
    nd = fr["nodes"][0]
    check(len(nd["x_peaks"]) == 1 and nd["y_peaks"] == [], nd)
    pk = nd["x_peaks"][0]
    amp = lambda w: abs(jeffcott_h(w))
    wp = golden_max(amp, 250, 350)
    T = amp(wp) / math.sqrt(2)
    lo, hi = bisect(lambda w: amp(w) - T, 150, wp), bisect(lambda w: amp(w) - T, wp, 500)
    q = wp / (hi - lo)
    errs = [abs(pk["frequency"] / wp - 1), abs(pk["amplitude"] / amp(wp) - 1),
            abs(pk["half_power"][0] / lo - 1), abs(pk["half_power"][1] / hi - 1),
            abs(pk["amplification_factor"] / q - 1)]
    print("measured: Jeffcott receptance peak at %.6f rad/s (single DOF %.6f), %.4e m/N, "
          "half-power %.4f, %.4f rad/s, Q %.5f (single DOF %.5f): largest relative difference "
          "%.1e (frequency %.1e, amplitude %.1e, half-power %.1e, Q %.1e)" % (
              pk["frequency"], wp, pk["amplitude"], pk["half_power"][0], pk["half_power"][1],
              pk["amplification_factor"], q, max(errs), errs[0], errs[1],
              max(errs[2:4]), errs[4]))
    check(pk["refined"] is True, pk)
    # amplitude and half-power frequencies to the shaft model's 4e-9
    # (test_jeffcott_receptance_is_the_single_dof_one).  The curve's own
    # rounding is ~5e-11 here (the shaft is 1000x steel's stiffness: K is
    # ill-conditioned), and a flat maximum |H| (1 - c d^2), c ~ 125, is
    # located to sqrt(5e-11 / c) ~ 6e-7 of its frequency: so is Q
    check(max(errs[1:4]) <= 1e-8 and errs[0] <= 2e-6 and errs[4] <= 2e-6, errs)


def test_peaks_refined_on_the_receptance_they_report():
    """On the paper rotor spinning at 1500 rad/s (gyroscopic, x and y
    coupled): every peak of x and y is at least its grid neighbours, and a
    request at exactly its frequency and its half-power frequencies gives
    its amplitude and amplitude / sqrt 2 of that component: the peaks are
    refined on |H_x| and |H_y|, not on the orbit's axis."""
    req = {"speed": 1500, "sweep": {"from": 100, "to": 3000, "step": 50, "input": "disk1.x"},
           "output": {"nodes": ["disk1", "disk2"]}}
    fr = frf(req)
    worst, count = 0.0, 0
    for nd in fr["nodes"]:
        for comp in ("x", "y"):
            grid = nd[comp + "_amp"]
            for pk in nd[comp + "_peaks"]:
                check(pk["refined"] is True, pk)
                i = min(range(len(grid)), key=lambda j: abs(fr["frequencies"][j] - pk["frequency"]))
                check(pk["amplitude"] >= max(grid[max(i - 1, 0):i + 2]), (pk, grid[i - 1:i + 2]))
                ws = [pk["frequency"]] + [w for w in pk["half_power"] if w is not None]
                at = frf(dict(req, sweep={"values": ws, "input": "disk1.x"},
                              output={"nodes": [nd["node"]]}))["nodes"][0][comp + "_amp"]
                want = [pk["amplitude"]] + [pk["amplitude"] / math.sqrt(2)] * (len(ws) - 1)
                worst = max([worst] + [abs(a / b - 1) for a, b in zip(at, want)])
                count += 1
    print("measured: %d receptance peaks of the paper rotor at 1500 rad/s (disk1, disk2; x, y): "
          "a request at each peak's and half-power frequencies against its amplitude and "
          "amplitude / sqrt 2: largest relative difference %.1e" % (count, worst))
    check(count >= 4 and worst <= 1e-11, (count, worst))


def superposition(W, extra):
    """The paper rotor's unbalance phasors at W at disk1 and disk2 (want)
    and the sum of frequency responses at speed W and frequency W to forces
    at its unbalanced disks (got), both with the request members extra."""
    nodes = {"output": {"nodes": ["disk1", "disk2"]}}
    ub = rotor_result(dict({"analysis": "unbalance_response", "sweep": {"values": [W]}},
                           **nodes, **extra))
    model = ub["request"]["model"]
    want = {e["node"]: (phasor(e, "x", 0), phasor(e, "y", 0))
            for e in ub["unbalance_response"]["lines"][0]["nodes"]}
    got = {n: [0j, 0j] for n in want}
    for name, d in model["disks"].items():
        u = d["m"] * d["e"] * W * W * cmath.exp(1j * d.get("phase", 0))
        if not u:
            continue
        for comp, f in (("x", u), ("y", -1j * u)):
            fr = frf(dict({"speed": W, "sweep": {"values": [W], "input": "%s.%s" % (name, comp)}},
                          **nodes, **extra))
            for nd in fr["nodes"]:
                got[nd["node"]][0] += f * phasor(nd, "x", 0)
                got[nd["node"]][1] += f * phasor(nd, "y", 0)
    return got, want


def largest_difference(got, want):
    return max(abs(g / w - 1) for n in want for g, w in zip(got[n], want[n]))


def test_superposition_is_the_unbalance_response():
    W = 1500.0
    got, want = superposition(W, {})
    worst = largest_difference(got, want)
    print("measured: the paper rotor at %g rad/s: the unbalance response against the sum of "
          "frequency responses to forces at its unbalanced disks, largest relative difference "
          "%.1e" % (W, worst))
    check(worst <= 1e-10, (got, want))


def test_superposition_about_the_operating_point():
    """linearisation "loaded" in a 5 G pull-up: the unbalance response
    solves the operating point at its speed, the frequency response once
    for all its frequencies (another code path); the superposition holds
    there, and the loaded response differs from the one at rest."""
    W, pull_up = 1500.0, {"attitude": "pitch", "G": 5}
    got, want = superposition(W, dict(pull_up, linearisation="loaded"))
    worst = largest_difference(got, want)
    rest_got, rest_want = superposition(W, pull_up)
    moved = largest_difference(rest_want, want)
    print("measured: the paper rotor at %g rad/s in a 5 G pull-up, linearised about its "
          "operating point: the unbalance response against the superposed frequency "
          "responses, largest relative difference %.1e; the response about the rest differs by "
          "%.1e" % (W, worst, moved))
    check(worst <= 1e-10 and moved > 1e-3, (worst, moved))


def test_superposition_on_two_spools():
    """The twin-spool rig at W: each excitation line of its unbalance
    response (1x from the LP disks, 1.3x from the HP disks, at their own
    frequencies ratio x W) is the superposition of frequency responses at
    speed W and frequency ratio x W to forces at that line's disks: both
    spools' gyroscopic terms at their own speeds, two code paths."""
    W = 600.0
    nodes = ["disk1", "disk3", "hp.node2"]
    ub = rotor_result({"analysis": "unbalance_response", "preset": "twin-spool",
                       "sweep": {"values": [W]}, "output": {"nodes": nodes}})
    model = ub["request"]["model"]
    worst, lines = 0.0, 0
    for ln in ub["unbalance_response"]["lines"]:
        w = ln["ratio"] * W
        got = {n: [0j, 0j] for n in nodes}
        for name, d in model["disks"].items():
            ratio = model["shafts"][d["shaft"]].get("speed_ratio", 1)
            u = d["m"] * d["e"] * w * w * cmath.exp(1j * d.get("phase", 0))
            if ratio != ln["ratio"] or not u:
                continue
            for comp, f in (("x", u), ("y", -1j * u)):
                fr = frf({"preset": "twin-spool", "speed": W,
                          "sweep": {"values": [w], "input": "%s.%s" % (name, comp)},
                          "output": {"nodes": nodes}})
                for nd in fr["nodes"]:
                    got[nd["node"]][0] += f * phasor(nd, "x", 0)
                    got[nd["node"]][1] += f * phasor(nd, "y", 0)
        for e in ln["nodes"]:
            want = (phasor(e, "x", 0), phasor(e, "y", 0))
            worst = max(worst, max(abs(g / v - 1) for g, v in zip(got[e["node"]], want)))
        lines += 1
    print("measured: twin-spool at %g rad/s, lines 1x and 1.3x: the unbalance response against "
          "the superposed frequency responses, largest relative difference %.1e" % (W, worst))
    check(lines == 2 and worst <= 1e-10, (lines, worst))


def ross_rotor3():
    brg = {"type": "linear", "kxx": 1e6, "kyy": 0.8e6, "cxx": 50, "cyy": 50}
    disk = lambda od, node: {"node": node, "m": 7810 * math.pi / 4 * (od ** 2 - 0.05 ** 2) * 0.07,
                             "Id": 0.1, "Ip": 0.2}
    return {"shaft": {"E": 211e9, "rho": 7810, "elements": [{"L": 0.25, "R": 0.025}] * 6},
            "disks": {"disk1": disk(0.28, 3), "disk2": disk(0.35, 5)},
            "bearings": {"b1": dict(brg, node=1), "b2": dict(brg, node=7)},
            "damping": {"alpha": 0, "beta": 0}, "g": 9.81}


def transfer(speed, src, dst):
    fr = frf({"preset": "none", "model": ross_rotor3(), "speed": speed,
              "sweep": {"values": [80, 200, 450], "input": src},
              "output": {"nodes": [dst.split(".")[0]]}})
    nd = fr["nodes"][0]
    return [phasor(nd, dst.split(".")[1], i) for i in range(3)]


def test_reciprocity_at_rest_and_gyroscopic_break():
    a, b = transfer(0, "disk1.x", "disk2.x"), transfer(0, "disk2.x", "disk1.x")
    rest = max(abs(p / q - 1) for p, q in zip(a, b))
    # at rest x and y do not couple; spinning, the gyroscopic term couples
    # them, and not reciprocally (Z(Omega)^T = Z(-Omega))
    zero = max(abs(p) for p in transfer(0, "disk1.x", "disk2.y"))
    a, b = transfer(2000, "disk1.x", "disk2.y"), transfer(2000, "disk2.y", "disk1.x")
    spin = max(abs(p / q - 1) for p, q in zip(a, b))
    print("measured: transfer disk1.x -> disk2.x against disk2.x -> disk1.x at rest: %.1e; "
          "disk1.x -> disk2.y at rest %.1e m/N; at 2000 rad/s disk1.x -> disk2.y against "
          "disk2.y -> disk1.x: %.1e (gyroscopic)" % (rest, zero, spin))
    check(rest <= 1e-9 and zero == 0 and spin >= 1e-3 and min(abs(p) for p in a) > 0,
          (rest, zero, spin))


def test_errors_and_defaults():
    bad = [({"sweep": {"param": "speed"}}, "/sweep/param"),
           ({"sweep": {"input": "disk1.z"}}, "/sweep/input"),
           ({"sweep": {"input": "nowhere.x"}}, "/sweep/input"),
           ({"sweep": {"continuation": True}}, "/sweep/continuation"),
           ({"sweep": {"values": [-1]}}, "/sweep/values/0"),
           ({"speed": -1}, "/speed")]
    for extra, ptr in bad:
        rc, out, err = rotor_validate(dict({"analysis": "frequency_response"}, **extra))
        check(rc != 0 and ('"%s"' % ptr) in out + err,
              (extra, ptr, out, err))
    rc, out, err = rotor_validate({"analysis": "frequency_response", "speed": 0})
    check(rc == 0, err)
    sw = json.loads(out)["sweep"]
    check(sw == {"param": "frequency", "from": 0, "to": 3000, "step": 10, "input": "disk1.x"}, sw)


def test_csv_table_is_the_document():
    req = {"analysis": "frequency_response", "speed": 1000,
           "sweep": {"values": [100, 500, 900], "input": "disk2.y"},
           "output": {"nodes": ["disk1", "bearing1"]}}
    with tempfile.TemporaryDirectory() as d:
        src = os.path.join(d, "req.json")
        with open(src, "w") as f:
            json.dump(req, f)
        p = subprocess.run([ROTOR, "run", src, "--csv"], capture_output=True, text=True,
                           timeout=120)
    check(p.returncode == 0, p.stderr)
    rows = p.stdout.strip().split("\n")
    check(rows[0] == "node,frequency [rad/s],x_amp [m/N],x_phase [rad],y_amp [m/N],y_phase [rad]",
          rows[0])
    fr = frf(req)
    want = [[nd["node"], w] + [nd[k][i] for k in ("x_amp", "x_phase", "y_amp", "y_phase")]
            for nd in fr["nodes"] for i, w in enumerate(fr["frequencies"])]
    got = [[f[0]] + [float(x) for x in f[1:]] for f in (r.split(",") for r in rows[1:])]
    check(got == want, (got, want))


def test_csv_peaks_table_is_the_document():
    req = {"analysis": "frequency_response", "speed": 1500,
           "sweep": {"from": 100, "to": 3000, "step": 50, "input": "disk1.x"},
           "output": {"nodes": ["disk1", "disk2"]}}
    with tempfile.TemporaryDirectory() as d:
        src = os.path.join(d, "req.json")
        with open(src, "w") as f:
            json.dump(req, f)
        p = subprocess.run([ROTOR, "run", src, "--csv", "--table", "frequency_peaks"],
                           capture_output=True, text=True, timeout=120)
    check(p.returncode == 0, p.stderr)
    rows = p.stdout.strip().split("\n")
    check(rows[0] == "node,direction,frequency [rad/s],amplitude [m/N],half_power_low [rad/s],"
          "half_power_high [rad/s],amplification_factor,refined", rows[0])
    num = lambda x: None if x == "" else float(x)
    got = [[f[0], f[1]] + [num(x) for x in f[2:7]] + [f[7] == "true"]
           for f in (r.split(",") for r in rows[1:])]
    want = [[nd["node"], c, pk["frequency"], pk["amplitude"], pk["half_power"][0],
             pk["half_power"][1], pk["amplification_factor"], pk["refined"]]
            for nd in frf(req)["nodes"] for c in ("x", "y") for pk in nd[c + "_peaks"]]
    # a half-power frequency outside the sweep is an empty field
    check(got == want and len(want) >= 4 and any(None in w for w in want), (got, want))


if __name__ == "__main__":
    sys.exit(run_tests([f for n, f in sorted(globals().items())
                        if n.startswith("test_") and callable(f)]))
