"""What the linear analyses linearise about (docs/model.md s6, docs/api.md
`linearisation`): the static equilibrium at rest (the default), or with
"loaded" the operating point at each speed, the rotor under gravity, the
maneuver's steady loads and disk moments at that speed, and the
circulatory stiffness of its shafts' internal damping.

Checked through build/rotor run:
- a Jeffcott rotor with internal damping on pinned supports: the operating
  point is the sag turned by the circulatory stiffness, z = z0 / (1 - i a)
  with a = W beta_i (the disk moves sideways by a of its sag), to the
  supports' compliance; its modes are the rest's (linear bearings: nothing
  the tangent depends on moved);
- the paper rotor in a 5 G pull-up, a yaw turn and with internal damping
  (no unbalance): the time response (Newmark from the rest state) settles
  on the operating point, its mean bearing loads and disk positions on the
  operating point's; the rest state is far off;
- the maneuver stiffens the Hertz contacts, so the loaded Campbell's first
  mode is higher than the rest's;
- two spools (the twin-spool rig, a Hertz inter-shaft bearing): the time
  response in a pull-up settles on the operating point too; a frame that
  only accelerates (4 g up) gives the modes of the rig at rest under 5 g;
- squeeze-film dampers: the ring moves off its damper's centre under the
  load (eccentricity and damping from there), and a load that puts it at
  the clearance fails that speed, naming the damper;
- the request: only the linear analyses take it, "rest" is left out of the
  normalised form (hashes hold), the frequency and unbalance responses
  carry the same operating point as the Campbell diagram, the CSV table.

Stdlib only; prints "N passed, N failed" last.
"""
import json
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import check, rotor_csv, rotor_result, rotor_validate, run as run_tests  # noqa: E402

E, R, L, MD, BETA_I = 2.1e11, 0.01, 0.5, 10.0, 1e-4


def jeffcott(beta_i=BETA_I):
    """A 10 kg disk at the middle of a light shaft on pinned (1e12 N/m)
    linear bearings, gravity on; 1 kg point masses on the bearing nodes."""
    brg = {"type": "linear", "kxx": 1e12, "kyy": 1e12, "cxx": 0, "cyy": 0}
    shaft = {"E": E, "rho": 1e-3, "elements": [{"L": L / 2, "R": R}] * 2,
             "internal_damping": beta_i}
    return {"shaft": shaft,
            "disks": {"d": {"node": 2, "m": MD, "Id": 0.1, "Ip": 0.2, "e": 0.0},
                      "e1": {"node": 1, "m": 1.0, "Id": 1e-6, "Ip": 0.0},
                      "e3": {"node": 3, "m": 1.0, "Id": 1e-6, "Ip": 0.0}},
            "bearings": {"b1": dict(brg, node=1), "b2": dict(brg, node=3)},
            "damping": {"alpha": 2.0, "beta": 0}, "g": 9.81}


def test_jeffcott_operating_point_is_the_sag_turned_by_the_circulatory_stiffness():
    speeds = [0, 200, 400, 800]
    req = {"analysis": "campbell", "preset": "none", "model": jeffcott(),
           "output": {"nodes": ["d"]}, "sweep": {"values": speeds}, "linearisation": "loaded"}
    c = rotor_result(req)
    ops = c["campbell"]["operating_points"]
    rest = c["model"]["static"]["d"]
    check(ops[0]["static"]["d"] == rest, (ops[0], rest))   # nothing turns at rest
    s = -rest["y"]
    worst = 0.0
    for w, op in zip(speeds, ops):
        a = w * BETA_I
        want = (a * s / (1 + a * a), -s / (1 + a * a))
        got = op["static"]["d"]
        err = max(abs(got["x"] - want[0]), abs(got["y"] - want[1])) / s
        worst = max(worst, err)
        check(op["speed"] == w, op["speed"])
    print("measured: disk at 800 rad/s (a = %.2f) x %.6e, y %.6e m against z0 / (1 - i a): "
          "%.6e, %.6e; worst %.1e of the sag" % (0.08, ops[-1]["static"]["d"]["x"],
                                                ops[-1]["static"]["d"]["y"],
                                                0.08 * s / 1.0064, -s / 1.0064, worst))
    check(worst <= 1e-5, worst)
    check(ops[-1]["static"]["d"]["x"] > 0.07 * s, ops[-1])   # turned, with the spin
    # linear bearings: the tangents do not depend on the state, the modes are the rest's
    del req["linearisation"]
    r = rotor_result(req)
    check(r["campbell"]["modes"] == c["campbell"]["modes"], "modes differ")
    check("operating_points" not in r["campbell"], sorted(r["campbell"]))


def paper_request(analysis, **kw):
    """The paper preset without unbalance (both disks e = 0)."""
    req = {"analysis": analysis,
           "model": {"disks": {"disk1": {"e": 0}, "disk2": {"e": 0}}},
           "output": {"nodes": ["disk1", "disk2"]}}
    req.update(kw)
    return req


def settles_on_operating_point(label, speed, tol, tol_f, request=paper_request, **kw):
    """The response's mean over its record (Newmark from the rest state,
    after 200 revolutions) against the Campbell operating point at speed:
    output node positions (to tol) and bearing loads (to tol_f; None: not
    checked), relative to how far the operating point is from the rest
    state (the varying compliance's ripple keeps the mean a little off).
    request(analysis, **kw) makes both requests (default the paper rotor's)."""
    c = rotor_result(request("campbell", sweep={"values": [speed]}, linearisation="loaded", **kw))
    op, rest = c["campbell"]["operating_points"][0], c["model"]
    r = rotor_result(request("response", speed=speed,
                             solver={"transient_revs": 200, "record_revs": 32}, **kw))
    worst = moved = 0.0
    for o in r["orbit"]:
        want, at_rest = op["static"][o["node"]], rest["static"][o["node"]]
        for k in ("x", "y"):
            worst = max(worst, abs(o["stats"][k]["mean"] - want[k]))
            moved = max(moved, abs(want[k] - at_rest[k]))
    worst_f = moved_f = 0.0
    for b, f in r["bearings"].items():
        for k in ("x", "y"):
            worst_f = max(worst_f, abs(f["mean_" + k] - op["bearing_loads"][b][k]))
            moved_f = max(moved_f, abs(op["bearing_loads"][b][k] - rest["bearing_loads"][b][k]))
    print("measured: %s at %g rad/s: the response's mean positions %.2e m from the operating "
          "point's (it is %.2e m from rest: %.1e), its bearing loads %.2f N (%.1f N: %.1e)"
          % (label, speed, worst, moved, worst / moved, worst_f, moved_f, worst_f / moved_f))
    check(worst <= tol * moved, (worst, moved))
    check(tol_f is None or worst_f <= tol_f * moved_f, (worst_f, moved_f))
    return c


def test_pull_up_response_settles_on_the_operating_point():
    c = settles_on_operating_point("pitch G = 5", 1500, 2e-3, 1e-4, attitude="pitch", G=5)
    # the load stiffens the Hertz contacts: the first mode rises
    r = rotor_result(paper_request("campbell", sweep={"values": [1500]}, attitude="pitch", G=5))
    f_load, f_rest = c["campbell"]["modes"][0]["freq"][0], r["campbell"]["modes"][0]["freq"][0]
    print("measured: first mode at 1500 rad/s, pitch G = 5: %.3f rad/s loaded, %.3f at rest"
          % (f_load, f_rest))
    check(f_load > 1.03 * f_rest, (f_load, f_rest))


def test_yaw_response_settles_on_the_operating_point():
    settles_on_operating_point("yaw G = 5", 2000, 2e-3, 1e-4, attitude="yaw", G=5)


def test_internal_damping_response_settles_on_the_operating_point():
    """The circulatory forces are internal: the bearings' loads do not move,
    the shaft does (sideways)."""
    settles_on_operating_point("internal damping 2e-4 s", 1000, 2e-2, None,
                               model={"disks": {"disk1": {"e": 0}, "disk2": {"e": 0}},
                                      "shaft": {"internal_damping": 2e-4}})


def twin_spool_request(analysis, **kw):
    """The twin-spool rig (HP at 1.3 times LP) without unbalance, its
    inter-shaft bearing a Hertz ball bearing; output at the four disks."""
    req = {"analysis": analysis, "preset": "twin-spool",
           "model": {"disks": {d: {"e": 0} for d in ("disk1", "disk2", "disk3", "disk4")}},
           "output": {"nodes": ["disk1", "disk2", "disk3", "disk4"]}}
    req.update(kw)
    return req


def test_twin_spool_response_settles_on_the_operating_point():
    """Two spools at their own speeds: the operating point holds the
    inter-shaft Hertz bearing's load (the spools' share of the pull-up)
    with the others', as the time response does."""
    c = settles_on_operating_point("twin-spool, pitch G = 5", 600, 2e-3, 1e-3,
                                   request=twin_spool_request, attitude="pitch", G=5)
    loads = c["campbell"]["operating_points"][0]["bearing_loads"]
    check("inter" in loads and abs(loads["inter"]["y"]) > 1, loads)


def test_steady_acceleration_is_heavier_gravity():
    """A frame that only accelerates (custom maneuver, no rotation) loads
    every lumped mass as more gravity would: the twin-spool rig linearised
    about its operating point under accel 4 g upwards has the modes of the
    same rig at rest under 5 g (every Hertz contact, the inter-shaft one
    included, at the heavier load), and both differ from 1 g's."""
    g, speeds = 9.8, [300, 900]
    accel = twin_spool_request("campbell", sweep={"values": speeds}, linearisation="loaded",
                               attitude="custom",
                               maneuver={"custom": {"omega": [0, 0, 0], "alpha": [0, 0, 0],
                                                    "accel": [0, 4 * g, 0]}})
    heavy = twin_spool_request("campbell", sweep={"values": speeds})
    heavy["model"]["g"] = 5 * g
    a = rotor_result(accel)["campbell"]["modes"]
    h = rotor_result(heavy)["campbell"]["modes"]
    one = rotor_result(twin_spool_request("campbell", sweep={"values": speeds}))["campbell"]["modes"]
    worst = moved = 0.0
    for ma, mh, m1 in zip(a, h, one):
        for fa, fh, f1 in zip(ma["freq"], mh["freq"], m1["freq"]):
            if fa is None or fh is None:
                continue
            worst = max(worst, abs(fa - fh) / fh)
            moved = max(moved, abs(fh - f1) / fh)
    print("measured: twin-spool at %s rad/s: modes linearised about the operating point under "
          "accel 4 g against those at rest under 5 g: %.1e relative (5 g against 1 g: %.1e)"
          % (speeds, worst, moved))
    check(len(a) == len(h) and worst <= 1e-9 and moved > 1e-3, (len(a), len(h), worst, moved))


SFD = {"R": 0.06477, "L": 0.02286, "c": 7.62e-5, "mu": 0.02797, "cavitation": "pi", "k": 2.5e7}


def test_dampers_move_off_centre_and_fail_at_their_clearance():
    md = {"bearings": {b: {"ring": {"k": 0, "c": 0, "sfd": SFD}} for b in ("bearing1", "bearing2")}}
    req = {"analysis": "campbell", "model": md, "attitude": "pitch", "G": 5,
           "linearisation": "loaded", "sweep": {"values": [1000, 2000]}}
    c = rotor_result(req)
    op = c["campbell"]["operating_points"][0]
    eps, eps0 = op["sfd"]["bearing1"]["eps"], c["model"]["sfd"]["bearing1"]["eps"]
    # the ring's extra load 5 G (m_disks/2 g) on the centring spring, over the clearance
    ring_dy = op["static"]["bearing1.ring"]["y"] - c["model"]["static"]["bearing1.ring"]["y"]
    want = abs(ring_dy) / SFD["c"]
    print("measured: bearing1's damper at pitch G = 5: eps %.4f (at rest %.1e), the ring's "
          "offset over the clearance %.4f; damping %s N s/m (at rest %s)"
          % (eps, eps0, want, op["sfd"]["bearing1"]["damping"][1][1],
             c["model"]["sfd"]["bearing1"]["damping"][1][1]))
    check(eps0 < 1e-9 and abs(eps - want) <= 0.02 * want and eps > 0.3, (eps, eps0, want))
    check(op["sfd"]["bearing1"]["damping"][1][1] > c["model"]["sfd"]["bearing1"]["damping"][1][1],
          op["sfd"])
    req["G"] = 10
    f = rotor_result(req)["campbell"]
    check(f["operating_points"] == [None, None], f["operating_points"])
    check(len(f["failures"]) == 2 and "bearing1" in f["failures"][0]["problem"]["detail"] and
          "eccentricity" in f["failures"][0]["problem"]["detail"], f["failures"])


def test_request_normal_form_sections_and_csv():
    rc, _, err = rotor_validate({"analysis": "response", "linearisation": "loaded"})
    check(rc != 0 and '"pointer":"/linearisation"' in err, err)
    rc, _, err = rotor_validate({"analysis": "campbell", "linearisation": "speed"})
    check(rc != 0 and '"pointer":"/linearisation"' in err and "rest, loaded" in err, err)
    rc, plain, _ = rotor_validate({"analysis": "campbell"})
    rc2, rest, _ = rotor_validate({"analysis": "campbell", "linearisation": "rest"})
    check(rc == 0 and rc2 == 0 and plain == rest and "linearisation" not in plain, rest)
    rc, loaded, _ = rotor_validate({"analysis": "campbell", "linearisation": "loaded"})
    check(rc == 0 and json.loads(loaded)["linearisation"] == "loaded", loaded)
    # the unbalance and frequency responses linearise about the same point
    kw = dict(attitude="roll", G=3, linearisation="loaded")
    c = rotor_result(dict(analysis="campbell", sweep={"values": [1200]}, **kw))
    u = rotor_result(dict(analysis="unbalance_response", sweep={"values": [1200]}, **kw))
    fr = rotor_result(dict(analysis="frequency_response", speed=1200,
                           sweep={"from": 100, "to": 300, "step": 100}, **kw))
    op = c["campbell"]["operating_points"][0]
    check(u["unbalance_response"]["operating_points"][0] == op, "unbalance")
    check(fr["frequency_response"]["operating_point"] == op, "frequency response")
    rows = rotor_csv(c, "operating_points")
    check(rows[0] == ["speed [rad/s]", "bearing", "load_x [N]", "load_y [N]", "x [m]", "y [m]",
                      "sfd_eps"], rows[0])
    check(len(rows) == 3 and rows[1][1] == "bearing1" and
          float(rows[1][2]) == op["bearing_loads"]["bearing1"]["x"] and
          float(rows[2][5]) == op["static"]["bearing2"]["y"], rows)
    check(rotor_csv(fr, "operating_points")[1][0] == "1200", rotor_csv(fr, "operating_points"))


if __name__ == "__main__":
    sys.exit(run_tests([f for n, f in sorted(globals().items())
                        if n.startswith("test_") and callable(f)]))
