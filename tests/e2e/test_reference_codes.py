"""rotord against a public rotordynamics code: reference numbers published
in the test suite of ROSS (Rotordynamic Open Source Software, Petrobras;
ross/tests/test_rotor_assembly.py: test_evals_sorted_rotor2,
test_campbell, test_static_analysis_rotor3). Only the numbers are taken;
the models are rebuilt here as rotord requests.

The rotors: steel shafts of 0.25 m Timoshenko elements, diameter 0.05 m
(ROSS's steel: E = 211 GPa, G = 81.2 GPa, so nu = E / 2G - 1, rho = 7810);
disks from geometry (width 0.07 m, bore 0.05 m, outer diameter 0.28 or
0.35 m: m = rho pi/4 (D^2 - d^2) w, Ip = m (D^2 + d^2) / 8,
Id = Ip / 2 + m w^2 / 12); linear bearings without damping at the shaft
ends. ROSS's nodes count from 0, rotord's from 1.

- rotor2: 2 elements, the 0.28 m disk at mid-span, bearings 1e6 N/m: the
  undamped frequencies at rest.
- rotor3: 6 elements, the disks at ROSS nodes 2 and 4, bearings kxx = 1e6,
  kyy = 0.8e6 N/m: the Campbell diagram at 0, 150 and 300 rad/s (the five
  lowest bending modes; ROSS's 6-DOF model also lists an axial mode at
  650.41 rad/s, which a lateral model does not have), and the static
  deflection under gravity (shaft and disks, g = 9.8065 as ROSS) measured
  from the line through the bearings.
- rotor5 and rotor6: 10 elements, bearings 1e6 N/m at ROSS nodes 2 and 8
  (overhung shaft ends); the disks at nodes 4 and 6 (rotor5) or 5 and 10
  (rotor6, the 0.35 m disk overhung at the end): the critical speeds
  (test_run_critical_speed), where the 1x line crosses a backward and a
  forward whirl branch, from a Campbell sweep at 50 rad/s steps
  (the crossings are root finds on the eigenvalue).
- rotor3's unbalance response (test_unbalance): 1 kg m at ROSS node 0 (a
  bearing node, so here a disk of 1e-6 kg at e = 1e6 m on node 1: the mass
  changes the rotor by 1e-8), undamped, at 50 and 100 rad/s: the amplitude
  seen by a probe at 45 degrees and the orbit's semi-major axis. ROSS
  reports the phase as a lag; rotord's x_phase is the phasor's argument
  (x = amp cos(w t + phase)), so the probe's phase is minus ROSS's.

- rotor3 at 2000 rad/s (test_kappa_rotor3): its first two roots; rotor4
  (rotor3's model, undamped) with 1e-3 kg m at ROSS node 2, then also at
  node 3 (test_freq_response_w_force): |x| and |y| at node 0 at 150, 300
  and 450 rad/s; the static deformation at every node of rotor5 and rotor6
  (bearings at ROSS nodes 2 and 8, overhung ends; massless probe disks give
  each node's position) and their bearing reactions (ROSS's shear-force
  jumps, 4 decimals), rotor3's reactions, and rotor3 with a 1 kg point mass
  on its bearing node 0 (test_static_analysis_rotor5/6/3,
  test_static_bearing_with_disks).

- Friswell, Penny, Garvey and Lees, Dynamics of Rotating Machines (2010),
  examples 5.9.1 (isotropic bearings), 5.9.2 (anisotropic), 5.9.5
  (damped bearings, 3e3 N s/m) and 5.9.9 (overhung disk), as ROSS's
  test_examples.py gives their frequencies: 6 elements of a 1.5 m shaft,
  at 0 and 4000 rev/min, to one unit of the printed last digit. 5.9.5's third pair is
  damped at zeta = 0.66: it appears with sweep.max_zeta 0.9 (the default
  0.5 drops it, docs/api.md); its natural frequency is |lambda| =
  freq / sqrt(1 - zeta^2). Also 5.9.3 (kyy = 0.2 MN/m, "mixed modes") at
  4000 rev/min, whose frequencies ROSS's test lists in Hz but compares after
  dividing by 2 pi with rtol 1, and 5.9.4 (cross-coupled bearings): ROSS
  builds it with kxy = 0.5 MN/m alone and compares at 4000 rev/min with
  rtol 1, which no model fails; the six printed frequencies are those of
  the symmetric coupling kxy = kyx = 0.5 MN/m (a bearing of principal
  stiffnesses 1.5 and 0.5 MN/m at 45 degrees) at rest, every digit.

Stdlib only."""
import json
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import check, rotor_result, run as run_tests  # noqa: E402

RHO, E, G_SHEAR = 7810.0, 211e9, 81.2e9
NU = E / (2 * G_SHEAR) - 1


def run(req):
    return rotor_result(req)


def disk(od, node):
    w, bore = 0.07, 0.05
    m = RHO * math.pi / 4 * (od ** 2 - bore ** 2) * w
    ip = m * (od ** 2 + bore ** 2) / 8
    return {"node": node, "m": m, "Id": ip / 2 + m * w ** 2 / 12, "Ip": ip}


def model(n_el, disks, kxx, kyy, beam="timoshenko"):
    bearings = {}
    for name, node in (("b1", 1), ("b2", n_el + 1)):
        bearings[name] = {"type": "linear", "node": node, "kxx": kxx, "kyy": kyy,
                          "cxx": 0, "cyy": 0}
    return {"shaft": {"E": E, "rho": RHO, "beam": beam, "nu": NU,
                      "elements": [{"L": 0.25, "R": 0.025}] * n_el},
            "disks": disks, "bearings": bearings,
            "damping": {"alpha": 0, "beta": 0}, "g": 9.8065, "shaft_gravity": True}


def campbell(mdl, speeds):
    r = run({"analysis": "campbell", "preset": "none", "model": mdl,
             "sweep": {"param": "speed", "values": speeds}})
    modes = r["campbell"]["modes"]
    return [sorted(m["freq"][j] for m in modes) for j in range(len(speeds))]


def rel(a, b):
    return abs(a - b) / abs(b)


def test_rotor2_frequencies_at_rest():
    # test_evals_sorted_rotor2: each bending frequency twice (x and y)
    ross = [215.3707255735, 598.0247411492, 3956.2249777612]
    mdl = model(2, {"d1": disk(0.28, 2)}, 1e6, 1e6)
    f = campbell(mdl, [0])[0]
    err = max(rel(f[2 * i + t], ross[i]) for i in range(3) for t in range(2))
    print("measured: ROSS rotor2 at rest, largest relative difference %.1e" % err)
    check(err < 1e-8, (f[:6], ross))
    # the shear term matters at the third mode: a Rayleigh beam is 1.3% off
    fr = campbell(model(2, {"d1": disk(0.28, 2)}, 1e6, 1e6, beam="rayleigh"), [0])[0]
    check(rel(fr[4], ross[2]) > 5e-3, fr[4])


def test_rotor3_campbell():
    # test_campbell (rotor4 = rotor3 built from sections), bending modes only
    ross = [[82.65303734, 86.65811435, 254.52047828, 274.31285391, 679.48903239],
            [82.60929602, 86.68625235, 251.70037114, 276.87787937, 652.85679897],
            [82.48132723, 86.76734307, 245.49092844, 282.33294699, 614.05536277]]
    mdl = model(6, {"d1": disk(0.28, 3), "d2": disk(0.35, 5)}, 1e6, 0.8e6)
    f = campbell(mdl, [0, 150, 300])
    err = max(rel(f[j][i], ross[j][i]) for j in range(3) for i in range(5))
    print("measured: ROSS rotor3 Campbell at 0, 150, 300 rad/s, largest relative "
          "difference %.1e" % err)
    check(err < 1e-8, (f, ross))


def test_rotor3_static_deflection():
    # test_static_analysis_rotor3: the deformation at the disks' nodes
    ross = {"d1": -7.884209e-04, "d2": -8.085602e-04}
    mdl = model(6, {"d1": disk(0.28, 3), "d2": disk(0.35, 5)}, 1e6, 0.8e6)
    mdl["damping"] = {"zeta1": 0.01, "zeta2": 0.01}
    r = run({"analysis": "response", "preset": "none", "model": mdl, "speed": 100,
             "solver": {"transient_revs": 0, "record_revs": 8}})
    st = r["model"]["static"]
    b1, b2 = st["b1"]["y"], st["b2"]["y"]
    err = 0
    for name, z in (("d1", 0.5), ("d2", 1.0)):
        y = st[name]["y"] - (b1 + (b2 - b1) * z / 1.5)
        err = max(err, rel(y, ross[name]))
        check(st[name]["x"] == 0, st[name])
    print("measured: ROSS rotor3 static deflection, largest relative difference %.1e" % err)
    check(err < 1e-6, (st, ross))


def test_rotor5_rotor6_critical_speeds():
    ross = {5: [86.10505193, 86.60492546, 198.93259257, 207.97165539, 244.95609413,
                250.53522782],
            6: [61.52110644, 63.72862198, 117.49491375, 118.55829421, 233.83724523,
                236.40346458]}
    disks = {5: {"d1": disk(0.28, 5), "d2": disk(0.35, 7)},
             6: {"d1": disk(0.28, 6), "d2": disk(0.35, 11)}}
    err = 0
    for k in (5, 6):
        mdl = model(10, disks[k], 1e6, 1e6)
        mdl["bearings"]["b1"]["node"], mdl["bearings"]["b2"]["node"] = 3, 9
        # a 50 rad/s step: the crossings are root finds, not
        # interpolations between speeds
        r = run({"analysis": "campbell", "preset": "none", "model": mdl,
                 "sweep": {"param": "speed", "from": 0, "to": 300, "step": 50}})
        line = r["campbell"]["lines"][0]
        check(line["label"] == "1x", line["label"])
        check(all(c["refined"] for c in line["crossings"]), line["crossings"])
        got = sorted((c["speed"], c["whirl"]) for c in line["crossings"])[:6]
        # each pair: the backward crossing first, then the forward one
        check([w for _, w in got] == ["backward", "forward"] * 3, got)
        err = max([err] + [rel(g[0], w) for g, w in zip(got, ross[k])])
    print("measured: ROSS rotor5, rotor6 critical speeds, largest relative difference %.1e" % err)
    check(err < 1e-7, err)   # ROSS prints 10 digits; we measured 9.4e-9


def test_rotor3_unbalance_response():
    ross_probe = [0.003158927232913641, 0.004620055491206476]
    ross_lag = [0.9096239298802793, 1.0057118170915373]
    ross_major = [0.0035259958428500164, 0.005518031001232163]
    disks = {"d1": disk(0.28, 3), "d2": disk(0.35, 5),
             "u": {"node": 1, "m": 1e-6, "Id": 0, "Ip": 0, "e": 1e6}}
    r = run({"analysis": "unbalance_response", "preset": "none",
             "model": model(6, disks, 1e6, 0.8e6),
             "sweep": {"param": "speed", "values": [50, 100]},
             "output": {"nodes": ["node1"]}})
    u = r["unbalance_response"]
    check(u["failures"] == [] and len(u["lines"]) == 1, u)
    node = u["lines"][0]["nodes"][0]
    err = 0
    for i in range(2):
        x = node["x_amp"][i] * complex(math.cos(node["x_phase"][i]), math.sin(node["x_phase"][i]))
        y = node["y_amp"][i] * complex(math.cos(node["y_phase"][i]), math.sin(node["y_phase"][i]))
        probe = (x + y) / math.sqrt(2)
        err = max(err, rel(abs(probe), ross_probe[i]), rel(node["major"][i], ross_major[i]),
                  abs(-math.atan2(probe.imag, probe.real) - ross_lag[i]))
    print("measured: ROSS rotor3 unbalance response (probe amplitude, phase, major axis), "
          "largest difference %.1e" % err)
    check(err < 1e-7, err)


def test_rotor3_at_2000_rad_s():
    # test_kappa_rotor3: the first two roots of rotor3 at 2000 rad/s
    f = campbell(model(6, {"d1": disk(0.28, 3), "d2": disk(0.35, 5)}, 1e6, 0.8e6), [2000])[0]
    err = max(rel(f[0], 77.37957042), rel(f[1], 88.98733511566752))
    print("measured: ROSS rotor3 at 2000 rad/s, first two roots, largest relative difference "
          "%.1e" % err)
    check(err < 1e-9, f[:2])


def test_rotor4_unbalance_response_one_and_two_unbalances():
    # test_freq_response_w_force: rotor4 (rotor3's model), undamped, 1e-3 kg m
    # at ROSS node 2 (the 0.28 m disk), then also at node 3 (no disk there: a
    # 1e-9 kg carrier); |x|, |y| at ROSS node 0 at 150, 300, 450 rad/s
    w = [150.0, 300.0, 450.0]
    ross = [{"x": [1.14259057e-06, 1.88932819e-04, 4.50376020e-05],
             "y": [3.02252319e-06, 1.50551126e-04, 4.98323245e-05]},
            {"x": [4.80337594e-06, 2.31170438e-04, 6.90062268e-05],
             "y": [3.15307288e-06, 1.87793923e-04, 8.08531462e-05]}]
    err = 0
    for two, want in zip((False, True), ross):
        disks = {"d1": disk(0.28, 3), "d2": disk(0.35, 5)}
        disks["d1"]["e"] = 1e-3 / disks["d1"]["m"]
        if two:
            disks["u3"] = {"node": 4, "m": 1e-9, "Id": 0, "Ip": 0, "e": 1e6}
        u = run({"analysis": "unbalance_response", "preset": "none",
                 "model": model(6, disks, 1e6, 0.8e6), "sweep": {"param": "speed", "values": w},
                 "output": {"nodes": ["node1"]}})["unbalance_response"]
        nd = u["lines"][0]["nodes"][0]
        for i in range(3):
            err = max(err, rel(nd["x_amp"][i], want["x"][i]), rel(nd["y_amp"][i], want["y"][i]))
    print("measured: ROSS rotor4 unbalance response, one and two unbalances, 12 amplitudes: "
          "largest relative difference %.1e" % err)
    check(err < 1e-7, err)


def static_with_probes(mdl, n_nodes):
    """The static state with a massless probe disk at every node without a
    disk (rotord reports the static position of disks and bearings)."""
    mdl = json.loads(json.dumps(mdl))
    used = {d["node"] for d in mdl["disks"].values()}
    for k in range(1, n_nodes + 1):
        if k not in used:
            mdl["disks"]["p%02d" % k] = {"node": k, "m": 0, "Id": 0, "Ip": 0}
    st = run({"analysis": "response", "preset": "none", "model": mdl, "speed": 100,
              "solver": {"transient_revs": 0, "record_revs": 8}})["model"]
    at = {d["node"]: st["static"][name]["y"] for name, d in mdl["disks"].items()}
    return st, [at[k] for k in range(1, n_nodes + 1)]


def test_static_overhung_rotors_and_reactions():
    # test_static_analysis_rotor5 and _rotor6: 10 elements, bearings at ROSS
    # nodes 2 and 8 (overhung ends), the deformation at every node (static y
    # less the line through the bearings) and the reactions (the jumps of
    # ROSS's shear force, printed to 4 decimals); test_static_analysis_rotor3's
    # reactions; rotor3 with a 1 kg point mass on its bearing node 0
    # (test_static_bearing_with_disks)
    cases = {
        "rotor5": ({"d1": disk(0.28, 5), "d2": disk(0.35, 7)},
                   [8.12651626e-04, 4.08939282e-04, None, -4.05876595e-04, -7.15824882e-04,
                    -8.36443708e-04, -7.35964234e-04, -4.23416398e-04, None, 4.28859620e-04,
                    8.52492302e-04], (75.1908 + 494.2745, 556.1716 + 75.1908)),
        "rotor6": ({"d1": disk(0.28, 6), "d2": disk(0.35, 11)},
                   [-1.03951876e-04, -4.93624668e-05, None, 3.74213098e-05, 7.66066703e-05,
                    1.29084322e-04, 1.85016673e-04, 1.72933811e-04, None, -3.96409257e-04,
                    -9.20006704e-04], (75.1908 + 104.1544, 441.0093 + 580.4733))}
    worst_d = worst_r = 0
    for name, (disks, defl, reac) in cases.items():
        mdl = model(10, disks, 1e6, 1e6)
        mdl["bearings"]["b1"]["node"], mdl["bearings"]["b2"]["node"] = 3, 9
        st, ys = static_with_probes(mdl, 11)
        for k, want in enumerate(defl):
            if want is not None:   # the bearing nodes: ROSS's residual of 1e-11 m
                d = ys[k] - (ys[2] + (ys[8] - ys[2]) * (0.25 * k - 0.5) / 1.5)
                worst_d = max(worst_d, rel(d, want))
        worst_r = max(worst_r, rel(st["bearing_loads"]["b1"]["y"], reac[0]),
                      rel(st["bearing_loads"]["b2"]["y"], reac[1]))
    st, _ = static_with_probes(model(6, {"d1": disk(0.28, 3), "d2": disk(0.35, 5)}, 1e6, 0.8e6), 7)
    worst_r3 = max(rel(st["bearing_loads"]["b1"]["y"], 494.274533),
                   rel(st["bearing_loads"]["b2"]["y"], 556.171636))
    mdl = model(6, {"d1": disk(0.28, 3), "d2": disk(0.35, 5),
                    "d0": {"node": 1, "m": 1.0, "Id": 0, "Ip": 0}}, 1e6, 0.8e6)
    st, ys = static_with_probes(mdl, 7)
    worst_r3 = max(worst_r3, rel(st["bearing_loads"]["b1"]["y"], 504.08103349786404))
    want = [-4.51249080e-04, -7.88420862e-04, -9.18114186e-04, -8.08560214e-04, -4.68788883e-04]
    for k in range(1, 6):
        worst_d = max(worst_d, rel(ys[k] - (ys[0] + (ys[6] - ys[0]) * k / 6), want[k - 1]))
    print("measured: ROSS rotor5, rotor6 (overhung) and rotor3 with a mass on its bearing node: "
          "static deformations %.1e, reactions %.1e (ROSS prints 4 decimals), rotor3's "
          "reactions %.1e (relative)" % (worst_d, worst_r, worst_r3))
    check(worst_d < 1e-6 and worst_r < 2e-6 and worst_r3 < 1e-8, (worst_d, worst_r, worst_r3))


def close_to_printed(got, printed):
    """|got - printed| within one unit of printed's last digit (the values
    are truncated or rounded: 5.9.1's 716.786 rad/s is printed 716.78)."""
    text = "%r" % printed
    decimals = len(text.split(".")[1]) if "." in text else 0
    return abs(got - printed) <= 10 ** -decimals + 1e-9


def test_friswell_examples():
    w4000 = 4000 * math.pi / 30
    two = {"d1": disk(0.28, 3), "d2": disk(0.35, 5)}
    # name, disks, (kxx, kyy[, kxy = kyx]), c, bearing nodes, max_zeta, Hz, at 0, at 4000
    # (None: the book's example gives no figures at that speed)
    cases = [
        ("5.9.1", two, (1e6, 1e6), 0, (1, 7), None, False,
         [86.66, 86.66, 274.31, 274.31, 716.78, 716.78],
         [85.39, 87.80, 251.78, 294.71, 600.18, 827.08]),
        ("5.9.2", {"d1": disk(0.28, 3), "d2": disk(0.35, 5)}, (1e6, 8e5), 0, (1, 7), None, False,
         [82.65, 86.66, 254.52, 274.31, 679.49, 716.79],
         [82.33, 86.86, 239.64, 287.25, 583.49, 806.89]),
        ("5.9.3", two, (1e6, 2e5), 0, (1, 7), None, True, None,
         [8.545, 13.77, 22.35, 44.06, 78.76, 120.4]),
        ("5.9.4", two, (1e6, 1e6, 5e5), 0, (1, 7), None, True,
         [11.66, 14.80, 33.97, 49.19, 97.97, 126.61], None),
        ("5.9.5", two, (1e6, 1e6), 3e3, (1, 7), 0.9, True,
         [13.89, 13.89, 46.54, 46.54, 103.22, 103.22],
         [13.68, 14.07, 41.98, 50.65, 104.25, 105.66]),
        ("5.9.9", {"d1": disk(0.35, 7)}, (10e6, 10e6), 0, (1, 5), None, False,
         [90.14, 90.14, 630.73, 630.73, 830.43, 830.43],
         [76.19, 103.91, 565.99, 634.23, 647.75, 1174.2]),
    ]
    wn_5_9_5 = [[13.91, 13.91, 48.18, 48.18, 137.06, 137.06],
                [13.70, 14.09, 43.61, 52.18, 122.37, 149.81]]
    for name, disks, k, c, nodes, max_zeta, hz, at0, at4000 in cases:
        mdl = model(6, disks, k[0], k[1])
        for b, node in zip(("b1", "b2"), nodes):
            mdl["bearings"][b].update({"node": node, "cxx": c, "cyy": c})
            if len(k) == 3:
                mdl["bearings"][b].update({"kxy": k[2], "kyx": k[2]})
        sweep = {"param": "speed", "values": [0, w4000]}
        if max_zeta:
            sweep["max_zeta"] = max_zeta
        r = run({"analysis": "campbell", "preset": "none", "model": mdl, "sweep": sweep})
        for j, book in enumerate((at0, at4000)):
            if book is None:
                continue
            modes = sorted((m["freq"][j], m["zeta"][j]) for m in r["campbell"]["modes"]
                           if m["freq"][j] is not None)[:6]
            scale = 1 / (2 * math.pi) if hz else 1
            got = [f * scale for f, _ in modes]
            check(all(close_to_printed(g, b) for g, b in zip(got, book)) and len(got) == 6,
                  (name, j, got, book))
            if name == "5.9.5":
                wn = [f * scale / math.sqrt(1 - z * z) for f, z in modes]
                check(all(close_to_printed(g, b) for g, b in zip(wn, wn_5_9_5[j])),
                      (name, "wn", j, wn, wn_5_9_5[j]))
    # the default drops 5.9.5's third pair (zeta 0.66)
    mdl = model(6, two, 1e6, 1e6)
    for b in ("b1", "b2"):
        mdl["bearings"][b].update({"cxx": 3e3, "cyy": 3e3})
    r = run({"analysis": "campbell", "preset": "none", "model": mdl,
             "sweep": {"param": "speed", "values": [0]}})
    f = sorted(m["freq"][0] / (2 * math.pi) for m in r["campbell"]["modes"])
    check(not any(abs(x - 103.22) < 1 for x in f), f)
    print("measured: Friswell 5.9.1, 5.9.2, 5.9.5, 5.9.9 at 0 and 4000 rev/min, 5.9.3 at "
          "4000 and 5.9.4 at rest: all 60 frequencies and 5.9.5's 12 natural frequencies "
          "within one unit of the printed last digit")


if __name__ == "__main__":
    sys.exit(run_tests([f for n, f in sorted(globals().items())
                        if n.startswith("test_") and callable(f)]))
