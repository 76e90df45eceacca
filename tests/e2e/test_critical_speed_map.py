"""The critical speed map (analysis critical_speed_map, docs/api.md,
docs/model.md s10): at each support stiffness k the swept bearings are
undamped isotropic springs k, the model loses its damping, and the map
lists the forward crossings of the 1x line of that model's Campbell
diagram (refined root finds), ascending; the swept bearings' own stiffness
curves and where the modes' curves meet them.

Checked through build/rotor run:
- ROSS's undamped critical speed maps (ross/tests/test_rotor_assembly.py,
  test_ucs_calc and test_ucs_calc_rotor2, synchronous: the successive
  forward critical speeds) of its rotor8 (rotor3's shaft and disks) and
  rotor2, bearings at logspace(6, 11, 20) N/m: every value below the
  20000 rad/s speed limit, to 1e-7;
- a Jeffcott rotor (stiff light shaft, a disk at mid-span) whose
  cylindrical critical speed is sqrt(2 k / M) at every k;
- each stiffness's critical speeds are bitwise those of a campbell request
  on the model with those springs, undamped, over the same speeds;
- constant linear bearings of stiffness k0: the support curve is k0, and
  the modes' curves meet it at the Campbell critical speeds of the model
  with k0, to the map's log-linear interpolation;
- errors with their pointers; the CSV tables hold the document's numbers.

Stdlib only; prints "N passed, N failed" last.
"""
import json
import math
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import ROTOR, check, rotor_result, rotor_validate, run as run_tests  # noqa: E402

RHO, E, G_SHEAR = 7810.0, 211e9, 81.2e9   # ROSS's steel
NU = E / (2 * G_SHEAR) - 1
UCS_K = [10 ** (6 + 5 * i / 19) for i in range(20)]   # numpy.logspace(6, 11, 20)


def disk(od, node, bore=0.05, width=0.07):
    m = RHO * math.pi / 4 * (od ** 2 - bore ** 2) * width
    ip = m * (od ** 2 + bore ** 2) / 8
    return {"node": node, "m": m, "Id": ip / 2 + m * width ** 2 / 12, "Ip": ip}


def ross_model(n_el, L, disks):
    brg = {"type": "linear", "kxx": 1e6, "kyy": 1e6, "cxx": 0, "cyy": 0}
    return {"shaft": {"E": E, "rho": RHO, "beam": "timoshenko", "nu": NU,
                      "elements": [{"L": L, "R": 0.025}] * n_el},
            "disks": disks,
            "bearings": {"b1": dict(brg, node=1), "b2": dict(brg, node=n_el + 1)},
            "damping": {"alpha": 0, "beta": 0}, "g": 9.8065, "shaft_gravity": True}


def run_map(model, sweep):
    return rotor_result({"analysis": "critical_speed_map", "preset": "none", "model": model,
                         "sweep": sweep})


# ROSS's synchronous rows (test_ucs_calc: rotor8; test_ucs_calc_rotor2)
ROSS_ROTOR8 = [
    [86.90424993, 96.07439757, 102.44368355, 106.4793955, 108.88395104, 110.26337332,
     111.03737524, 111.46625295, 111.70223863, 111.83158678, 111.9023347, 111.94098589,
     111.96208851, 111.97360604, 111.97989096, 111.98332019, 111.98519116, 111.98621193,
     111.98676882, 111.98707265],
    [288.61681387, 340.2268304, 381.1079096, 409.06350367, 426.3367896, 436.40207642,
     442.08713715, 445.24635051, 446.98699943, 447.94170533, 448.46406291, 448.7494886,
     448.90533871, 448.99040391, 449.03682385, 449.0621522, 449.07597137, 449.08351086,
     449.0876242, 449.08986829],
    [925.78185127, 1119.90966576, 1392.50590974, 1750.68004093, 2182.0883474,
     2636.00694936, 3028.14253219, 3302.1410502, 3467.15137752, 3559.91633395,
     3610.85969749, 3638.66057981, 3653.81442225, 3662.07522781, 3666.57962521,
     3669.03626945, 3670.37627387, 3671.10725239, 3671.50602245, 3671.72356858],
    [1115.3680757, 1270.72738636, 1513.13125359, 1856.25476513, 2290.15538281,
     2763.19618667, 3184.21829187, 3484.87824241, 3668.02539974, 3771.46132472,
     3828.3605264, 3859.43124229, 3876.37175328, 3885.60756844, 3890.64388364,
     3893.39070372, 3894.8890089, 3895.7063473, 3896.15223098, 3896.39548013]]
ROSS_ROTOR2 = [
    [215.371329, 283.812357, 366.877867, 460.566615, 555.704705, 640.471324, 706.315117,
     751.667171, 780.222437, 797.164913, 806.859321, 812.290756, 815.297782, 816.951585,
     817.857830, 818.353436, 818.624175, 818.771986, 818.852657, 818.896678],
    [1.88802037e03, 2.28476088e03, 2.78000154e03, 3.41117879e03, 4.23129187e03,
     5.31089177e03, 6.73193403e03, 8.56265868e03, 1.08004453e04, 1.32860389e04,
     1.56703469e04, 1.75831951e04, 1.88890430e04, 1.96891387e04, 2.01514788e04,
     2.04110573e04, 2.05547675e04, 2.06337750e04, 2.06770552e04, 2.07007192e04],
    [4.00701928e03, 4.11399080e03, 4.30342165e03, 4.63058499e03, 5.17436636e03,
     6.03219769e03, 7.30332537e03, 9.05967180e03, 1.12948065e04, 1.38430517e04,
     1.63370844e04, 1.83684523e04, 1.97674949e04, 2.06278515e04, 2.11255558e04,
     2.14050391e04, 2.15597608e04, 2.16448157e04, 2.16914058e04, 2.17168786e04]]


# ROSS's non-synchronous rows (run_ucs(synchronous=False), its default):
# the distinct natural frequencies at rest
ROSS_AT_REST = {
    "rotor2": [
        [215.37072557, 283.80994851, 366.86912206, 460.53914551, 555.6339197, 640.32650515,
         706.0780713, 751.34310872, 779.83176945, 796.72990074, 806.39721162, 811.81289519,
         814.81102149, 816.45987555, 817.36339085, 817.85749941, 818.1274194, 818.27478247,
         818.35520922, 818.39909624],
        [598.02474114, 799.46636352, 1057.70436175, 1373.74248509, 1729.64320906,
         2079.77186424, 2367.99373458, 2567.69744007, 2690.52418862, 2761.4174174,
         2801.13738888, 2823.0913233, 2835.14811303, 2841.74862093, 2845.35623074,
         2847.32634838, 2848.40174108, 2848.98860223, 2849.30882097, 2849.4835338],
        [3956.224973, 4062.07552707, 4249.58400228, 4573.6000451, 5112.58991935,
         5963.9057796, 7227.66815371, 8977.98586645, 11209.15347504, 13742.89203466,
         16175.83274873, 18056.34394912, 19282.21914334, 20006.24626009, 20414.15343628,
         20639.66981718, 20763.42435719, 20831.12561174, 20868.11080392, 20888.30264105],
        [4965.28982295, 5025.38045612, 5136.67510967, 5343.17672239, 5723.17881707,
         6398.10091437, 7508.44360294, 9150.62680727, 11311.73143116, 13795.63516793,
         16186.47408516, 18081.26060018, 19332.61770536, 20072.40777584, 20489.35934417,
         20719.90875241, 20846.4293277, 20915.646125, 20953.45866009, 20974.10006581]],
    "rotor8": [
        [86.65811435, 95.66057326, 101.86825429, 105.77854216, 108.09888143, 109.42658356,
         110.17043717, 110.58225348, 110.80874181, 110.93285112, 111.00072364,
         111.03780095, 111.05804338, 111.06909117, 111.07511968, 111.07840898,
         111.0802036, 111.08118271, 111.08171688, 111.0820083],
        [274.31285391, 325.11814102, 366.19875009, 394.79384259, 412.67726755,
         423.17290554, 429.12464766, 432.439225, 434.26762238, 435.27109643, 435.82032762,
         436.12049426, 436.28441024, 436.37388292, 436.42270952, 436.44935147,
         436.46388748, 436.47181809, 436.47614484, 436.47850536],
        [716.78631221, 838.8349461, 975.91941882, 1094.44878855, 1172.5681763, 1216.43412434,
         1239.90023448, 1252.41864548, 1259.14192099, 1262.77498349, 1264.74615415,
         1265.81822821, 1266.4021086, 1266.72035103, 1266.89388148, 1266.98852606,
         1267.04015246, 1267.06831513, 1267.08367898, 1267.09206063],
        [1066.1562004, 1194.71380733, 1383.21963246, 1611.2607587, 1811.78963328,
         1932.88449588, 1992.93768733, 2022.35515478, 2037.28135654, 2045.0830944,
         2049.23769603, 2051.47407412, 2052.68517943, 2053.34324267, 2053.70146233,
         2053.89665559, 2054.00307642, 2054.06111426, 2054.09277044, 2054.11003892]]}


def test_ross_maps_at_rest():
    worst, n = 0.0, 0
    cases = (("rotor8", ross_model(6, 0.25, {"d1": disk(0.28, 3), "d2": disk(0.35, 5)})),
             ("rotor2", ross_model(2, 0.25, {"d1": disk(0.28, 2)})))
    for name, mdl in cases:
        cm = run_map(mdl, {"values": UCS_K, "synchronous": False})["critical_speed_map"]
        check(cm["synchronous"] is False and cm["failures"] == [], name)
        for j, row in enumerate(ROSS_AT_REST[name]):
            for i, want in enumerate(row):
                rel = abs(cm["modes"][j]["speed"][i] / want - 1)
                check(rel <= 1e-6, (name, j, i, cm["modes"][j]["speed"][i], want))
                worst, n = max(worst, rel), n + 1
    print("measured: ROSS's maps at rest (synchronous false) of rotor8 and rotor2, %d values, "
          "largest relative difference %.1e (ROSS's rtol 1e-6)" % (n, worst))
    check(n == 160, n)


def test_ross_undamped_critical_speed_maps():
    worst, n = 0.0, 0
    cases = (("rotor8", ross_model(6, 0.25, {"d1": disk(0.28, 3), "d2": disk(0.35, 5)}),
              5000, 25, ROSS_ROTOR8),
             ("rotor2", ross_model(2, 0.25, {"d1": disk(0.28, 2)}), 20000, 100, ROSS_ROTOR2))
    for name, mdl, top, step, rows in cases:
        cm = run_map(mdl, {"values": UCS_K, "speeds": {"from": 0, "to": top, "step": step}})
        cm = cm["critical_speed_map"]
        check(cm["stiffness"] == UCS_K and cm["bearings"] == ["b1", "b2"] and
              cm["failures"] == [], (name, cm["bearings"], cm["failures"]))
        for j, row in enumerate(rows):
            for i, want in enumerate(row):
                if want >= top:
                    continue   # beyond the speeds searched
                got = cm["modes"][j]["speed"][i]
                rel = abs(got / want - 1)
                check(rel <= 1e-7, (name, j, i, got, want, rel))
                worst, n = max(worst, rel), n + 1
        check(all(x["refined"] for row in cm["critical"] for x in row), name)
    print("measured: ROSS's synchronous maps of rotor8 and rotor2, %d values, largest relative "
          "difference %.1e" % (n, worst))
    check(n >= 120, n)


def jeffcott(k=1e6):
    els = [{"L": 0.25, "R": 0.05}] * 2
    brg = {"type": "linear", "kxx": k, "kyy": k, "cxx": 300, "cyy": 300}
    return {"shaft": {"E": 2.1e14, "rho": 1.0, "elements": els},
            "disks": {"d": {"node": 2, "m": 20.0, "Id": 0.1, "Ip": 0.2}},
            "bearings": {"b1": dict(brg, node=1), "b2": dict(brg, node=3)},
            "damping": {"alpha": 1.0, "beta": 1e-5}, "g": 0}


def test_jeffcott_cylindrical_critical_speed():
    ks = [1e5, 1e6, 1e7]
    cm = run_map(jeffcott(), {"values": ks, "speeds": {"from": 0, "to": 2000, "step": 20}})
    cm = cm["critical_speed_map"]
    mass = 20.0 + 1.0 * math.pi * 0.05 ** 2 * 0.5
    worst = 0.0
    for i, k in enumerate(ks):
        want = math.sqrt(2 * k / mass)
        got = min(cm["critical"][i], key=lambda x: abs(x["speed"] - want))["speed"]
        worst = max(worst, abs(got / want - 1))
    print("measured: Jeffcott cylindrical critical speed against sqrt(2 k / M) at k = 1e5, "
          "1e6, 1e7: largest relative difference %.1e (the shaft's flexibility 2k / (48 E I / "
          "L^3) <= 5e-5)" % worst)
    check(worst <= 6e-5, worst)


def test_each_stiffness_is_the_campbell_of_its_model():
    ks = [3e6, 5e7]
    sp = {"from": 0, "to": 3000, "step": 50}
    cm = rotor_result({"analysis": "critical_speed_map", "sweep": dict(values=ks, speeds=sp)})
    cm = cm["critical_speed_map"]
    check(cm["bearings"] == ["bearing1", "bearing2"], cm["bearings"])
    for i, k in enumerate(ks):
        # the paper rotor's ball bearings replaced by undamped springs k
        spring = {"type": "linear", "kxx": k, "kyy": k, "kxy": 0, "kyx": 0, "cxx": 0,
                  "cyy": 0, "cxy": 0, "cyx": 0}
        mdl = {"bearings": {"bearing1": spring, "bearing2": spring},
               "damping": {"alpha": 0, "beta": 0}}
        cam = rotor_result({"analysis": "campbell", "model": mdl,
                            "sweep": dict(sp, param="speed")})["campbell"]
        want = sorted(x["speed"] for x in cam["crossings"] if x["whirl"] == "forward")
        got = [x["speed"] for x in cm["critical"][i]]
        check(got == want and len(got) >= 2, (k, got, want))
    print("measured: the map's critical speeds at 3e6 and 5e7 N/m are bitwise the Campbell "
          "diagram's forward crossings of the paper rotor on those springs, undamped")


def test_two_spools_each_line_is_the_campbell_one():
    """The twin-spool rig: besides the 1x line, the map lists the HP spool's
    line (1.3x: where a mode whirling forward meets 1.3 x speed), each
    stiffness's bitwise those of a campbell request on the rig with its six
    bearings to ground as those undamped springs (the inter-shaft bearing
    left as it is)."""
    ks, sp = [3e7, 3e8], {"from": 0, "to": 2000, "step": 50}
    cm = rotor_result({"analysis": "critical_speed_map", "preset": "twin-spool",
                       "sweep": {"values": ks, "speeds": sp}})["critical_speed_map"]
    check(cm["bearings"] == ["bearing%d" % i for i in range(1, 7)], cm["bearings"])
    lines = cm.get("lines") or []
    check([(l["label"], l["shafts"], l["sense"]) for l in lines] == [("1.3x", ["hp"], "forward")],
          lines)
    for i, k in enumerate(ks):
        spring = {"type": "linear", "kxx": k, "kyy": k, "kxy": 0, "kyx": 0, "cxx": 0, "cyy": 0,
                  "cxy": 0, "cyx": 0}
        mdl = {"bearings": {"bearing%d" % b: spring for b in range(1, 7)},
               "damping": {"alpha": 0, "beta": 0}}
        cam = rotor_result({"analysis": "campbell", "preset": "twin-spool", "model": mdl,
                            "sweep": dict(sp, param="speed")})["campbell"]
        by = {ln["label"]: ln["critical_speeds"] for ln in cam["lines"]}
        check([x["speed"] for x in cm["critical"][i]] == by["1x"], (k, cm["critical"][i], by))
        check([x["speed"] for x in lines[0]["critical"][i]] == by["1.3x"] and by["1.3x"],
              (k, lines[0]["critical"][i], by))
    print("measured: twin-spool map at 3e7 and 3e8 N/m: the 1x and 1.3x lines' critical speeds "
          "bitwise the Campbell diagram's of the rig on those springs (%d and %d at 3e7)"
          % (len(cm["critical"][0]), len(lines[0]["critical"][0])))


def test_constant_supports_meet_at_their_critical_speeds():
    k0 = 2.5e7
    mdl = ross_model(6, 0.25, {"d1": disk(0.28, 3), "d2": disk(0.35, 5)})
    for b in ("b1", "b2"):
        mdl["bearings"][b].update({"kxx": k0, "kyy": k0})
    sp = {"from": 0, "to": 5000, "step": 25}
    ks = [10 ** (6 + i / 8) for i in range(33)]   # 8 points a decade
    cm = run_map(mdl, {"values": ks, "speeds": sp})["critical_speed_map"]
    sup = {s["bearing"]: s for s in cm["support"]}
    check(set(sup) == {"b1", "b2"} and all(v == k0 for s in sup.values()
                                           for v in s["kxx"] + s["kyy"]), sup)
    cam = rotor_result({"analysis": "campbell", "preset": "none", "model": mdl,
                        "sweep": dict(sp, param="speed")})["campbell"]
    crit = sorted(x["speed"] for x in cam["crossings"] if x["whirl"] == "forward")
    worst = 0.0
    for x in cm["intersections"]:
        check(abs(x["stiffness"] / k0 - 1) <= 1e-9, x)
        worst = max(worst, abs(x["speed"] / crit[x["mode"]] - 1))
    # every mode below the top speed meets both bearings' curves in x and y
    n_modes = len(cm["modes"])
    check(len(cm["intersections"]) == 4 * n_modes and n_modes >= 3, (n_modes, cm["intersections"]))
    print("measured: constant supports %.1e N/m: %d intersections at k0 to 1e-9, their speeds "
          "against the Campbell critical speeds at k0: %.1e (refined: the map at the root "
          "find's trial stiffnesses)" % (k0, len(cm["intersections"]), worst))
    check(all(x["refined"] for x in cm["intersections"]) and worst <= 1e-9, worst)


def test_speed_dependent_support_is_met_where_it_says():
    """A bearing tabulated over speed (the stiffness rising with it): each
    intersection found by the root finds is a stiffness k* whose own map
    point has the mode's critical speed w* with the bearing's table giving
    k* at w*: K(w*) = k* and crit(k*) = w*."""
    ex = json.load(open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..",
                                     "examples", "campbell-bearing-table.json")))
    mdl = ex["model"]
    sp = {"from": 0, "to": 1500, "step": 25}
    cm = run_map(mdl, {"from": 1e6, "to": 1e10, "points": 17, "speeds": sp})
    cm = cm["critical_speed_map"]
    xs = [x for x in cm["intersections"] if x["bearing"] == "b1"]
    check(len(xs) >= 2 and all(x["refined"] for x in xs), xs)
    sup = cm["support"][0]
    worst_k = worst_w = 0.0
    for x in xs:
        key = "kxx" if x["direction"] == "x" else "kyy"
        # the curve at w*: linear between the map's speeds, as the map reads it
        speeds, K = cm["speeds"], sup[key]
        i = max(k for k in range(len(speeds) - 1) if speeds[k] <= x["speed"])
        Kw = K[i] + (x["speed"] - speeds[i]) / (speeds[i + 1] - speeds[i]) * (K[i + 1] - K[i])
        worst_k = max(worst_k, abs(Kw / x["stiffness"] - 1))
        own = run_map(mdl, {"values": [x["stiffness"]], "speeds": sp})["critical_speed_map"]
        worst_w = max(worst_w, abs(own["modes"][x["mode"]]["speed"][0] / x["speed"] - 1))
    print("measured: a tabulated bearing: %d intersections, K(w*) against k* %.1e, the map's "
          "critical speed at k* against w* %.1e (relative)" % (len(xs), worst_k, worst_w))
    check(worst_k <= 1e-9 and worst_w <= 1e-12, (worst_k, worst_w))


def test_ball_bearing_supports_bracket_the_critical_speed():
    """The paper rotor's ball bearings: their static tangent (in series
    with the ring's spring) is stiffer in y (gravity loads them) than in x;
    the first mode's curve meets the x and y curves on either side of the
    Campbell diagram's first forward critical speed."""
    cm = rotor_result({"analysis": "critical_speed_map"})["critical_speed_map"]
    cam = rotor_result({"analysis": "campbell"})["campbell"]
    first = min(cam["critical_speeds"])
    s = cm["support"][0]
    check(s["bearing"] == "bearing1" and s["kyy"][0] > s["kxx"][0] > 0, s)
    m0 = {x["direction"]: x["speed"] for x in cm["intersections"]
          if x["bearing"] == "bearing1" and x["mode"] == 0}
    print("measured: paper rotor: mode 0 meets bearing1's x curve at %.1f and its y curve at "
          "%.1f rad/s; the Campbell diagram's first critical speed %.1f" % (m0["x"], m0["y"],
                                                                            first))
    check(m0["x"] < first < m0["y"], (m0, first))
    # the default request: 26 stiffnesses from 1e5 to 1e10 N/m, log-spaced
    ks = cm["stiffness"]
    check(len(ks) == 26 and ks[0] == 1e5 and ks[-1] == 1e10 and
          abs(ks[1] / ks[0] - 10 ** 0.2) < 1e-12, ks[:3])


def test_errors_have_pointers():
    bad = [({"param": "speed"}, "/sweep/param"),
           ({"values": [1e6, -1]}, "/sweep/values/1"),
           ({"values": [1e6], "points": 5}, "/sweep/values"),
           ({"points": 1}, "/sweep/points"),
           ({"bearings": ["nope"]}, "/sweep/bearings/0"),
           ({"bearings": ["bearing1", "bearing1"]}, "/sweep/bearings/1"),
           ({"speeds": {"values": [0, 500, 400]}}, "/sweep/speeds"),
           ({"speeds": {"from": 0, "to": 3000, "step": 50, "param": "G"}}, "/sweep/speeds/param"),
           ({"step": 10}, "/sweep/step")]
    for sweep, ptr in bad:
        rc, out, err = rotor_validate({"analysis": "critical_speed_map", "sweep": sweep})
        check(rc != 0 and ('"%s"' % ptr) in out + err, (sweep, ptr, out, err))
    # a damper left as it is: an undamped map must sweep it
    sfd = {"R": 0.06477, "L": 0.02286, "c": 7.62e-5, "mu": 0.02797, "k": 2.5e7}
    mdl = {"bearings": {"bearing2": {"ring": {"k": 0, "c": 0, "sfd": sfd}}}}
    rc, out, err = rotor_validate({"analysis": "critical_speed_map", "model": mdl,
                                   "sweep": {"bearings": ["bearing1"]}})
    check(rc != 0 and '"/sweep/bearings"' in out + err and "squeeze-film" in out + err,
          (out, err))
    # the normalised request states the defaults
    rc, out, err = rotor_validate({"analysis": "critical_speed_map"})
    sw = json.loads(out)["sweep"]
    check(sw == {"param": "k", "from": 1e5, "to": 1e10, "points": 26,
                 "speeds": {"from": 0, "to": 3000, "step": 50}, "synchronous": True,
                 "bearings": ["bearing1", "bearing2"]}, sw)


def test_csv_tables_are_the_document():
    req = {"analysis": "critical_speed_map", "sweep": {"values": [1e6, 1e8]}}
    with tempfile.TemporaryDirectory() as d:
        src = os.path.join(d, "req.json")
        with open(src, "w") as f:
            json.dump(req, f)
        out = {}
        for t in ("critical_speed_map", "support_intersections"):
            p = subprocess.run([ROTOR, "run", src, "--csv", "--table", t], capture_output=True,
                               text=True, timeout=120)
            check(p.returncode == 0, p.stderr)
            out[t] = p.stdout.strip().split("\n")
    cm = rotor_result(req)["critical_speed_map"]
    rows = out["critical_speed_map"]
    check(rows[0] == "line,index,k [N/m],mode,speed [rad/s],whirl_index,refined,problem",
          rows[0])
    want = [("1x", i, k, j, x["speed"]) for i, (k, row) in enumerate(zip(cm["stiffness"],
                                                                         cm["critical"]))
            for j, x in enumerate(row)]
    got = [(f[0], int(f[1]), float(f[2]), int(f[3]), float(f[4])) for f in
           (r.split(",") for r in rows[1:])]
    check(got == want, (got, want))
    rows = out["support_intersections"]
    check(rows[0] == "bearing,direction,mode,k [N/m],speed [rad/s],refined" and
          len(rows) == 1 + len(cm["intersections"]), rows)


if __name__ == "__main__":
    sys.exit(run_tests([f for n, f in sorted(globals().items())
                        if n.startswith("test_") and callable(f)]))
