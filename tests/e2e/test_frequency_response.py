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
  and frequency W to forces at each unbalanced disk; on the twin-spool rig
  each excitation line (1x, 1.3x) at its own frequency;
- reciprocity (Maxwell-Betti): at rest the transfer from disk1.x to
  disk2.y equals the one from disk2.y to disk1.x; spinning, the gyroscopic
  term breaks it;
- errors with their pointers, speed 0 allowed; the CSV table holds the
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
from harness import ROTOR, check, rotor_result, rotor_validate, run as run_tests  # noqa: E402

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


def test_superposition_is_the_unbalance_response():
    W = 1500.0
    ub = rotor_result({"analysis": "unbalance_response", "sweep": {"values": [W]},
                       "output": {"nodes": ["disk1", "disk2"]}})
    model = ub["request"]["model"]
    want = {e["node"]: (phasor(e, "x", 0), phasor(e, "y", 0))
            for e in ub["unbalance_response"]["lines"][0]["nodes"]}
    got = {n: [0j, 0j] for n in want}
    for name, d in model["disks"].items():
        u = d["m"] * d["e"] * W * W * cmath.exp(1j * d.get("phase", 0))
        if not u:
            continue
        for comp, f in (("x", u), ("y", -1j * u)):
            fr = frf({"speed": W, "sweep": {"values": [W], "input": "%s.%s" % (name, comp)},
                      "output": {"nodes": ["disk1", "disk2"]}})
            for nd in fr["nodes"]:
                got[nd["node"]][0] += f * phasor(nd, "x", 0)
                got[nd["node"]][1] += f * phasor(nd, "y", 0)
    worst = max(abs(g / w - 1) for n in want for g, w in zip(got[n], want[n]))
    print("measured: the paper rotor at %g rad/s: the unbalance response against the sum of "
          "frequency responses to forces at its unbalanced disks, largest relative difference "
          "%.1e" % (W, worst))
    check(worst <= 1e-10, (got, want))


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


if __name__ == "__main__":
    sys.exit(run_tests([f for n, f in sorted(globals().items())
                        if n.startswith("test_") and callable(f)]))
