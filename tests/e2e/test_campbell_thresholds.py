"""The stability thresholds of a Campbell diagram (docs/model.md s10,
docs/api.md `campbell.stability_thresholds`): where a tracked mode's
damping ratio changes sign, refined by a root find on zeta.

Checked through build/rotor run:
- a rigid rotor (a 1e4-times-steel shaft, a disk at mid-span) on two
  linear bearings k, c whose cross-coupled stiffness q = kxy = -kyx is
  tabulated over speed, up from 0 to 1.6 c w at 2000 rad/s and back to 0
  at 4000: its forward cylindrical mode (one mass M, w^2 = 2k/M) is
  undamped where q = c w, so it loses its stability at 1250 rad/s and
  regains it at 2750, exactly; the refined thresholds on a 500 rad/s sweep
  are those speeds, forward, at the frequency w;
- the paper rotor on cross-coupled linear bearings (q rising with speed, a
  flexible gyroscopic rotor with Rayleigh damping: no closed form): at
  1e-8 of the threshold on either side the mode's zeta has the two signs,
  and a threshold is not an interpolation between a 100 rad/s grid's
  speeds (the interpolation is checked to be off by more);
- the paper's own Campbell (ball bearings) and an undamped rotor have none;
- a fine mesh (128 elements), whose roots' error bounds are far above
  their rounding: a mildly unstable mode is found, where the 4-element
  mesh has it;
- the CSV table campbell_thresholds holds the document's numbers.

Stdlib only; prints "N passed, N failed" last.
"""
import math
import os
import subprocess
import sys
import json

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import ROTOR, check, rotor_csv, rotor_result, run as run_tests  # noqa: E402

K, C, RHO, R, L, MD = 1e6, 200.0, 7850.0, 0.03, 0.1, 20.0
M = MD + RHO * math.pi * R * R * 4 * L
W = math.sqrt(2 * K / M)


def rigid(q_peak, c=C):
    brg = {"type": "linear", "speeds": [0, 2000, 4000], "kxx": K, "kyy": K,
           "kxy": [0, q_peak, 0], "kyx": [0, -q_peak, 0], "cxx": c, "cyy": c}
    return {"analysis": "campbell", "preset": "none",
            "model": {"shaft": {"E": 2.07e15, "rho": RHO, "elements": [{"L": L, "R": R}] * 4},
                      "disks": {"d": {"node": 3, "m": MD, "Id": 0.1, "Ip": 0.2}},
                      "bearings": {"b1": dict(brg, node=1), "b2": dict(brg, node=5)},
                      "damping": {"alpha": 0, "beta": 0}, "g": 0},
            "sweep": {"from": 0, "to": 3000, "step": 500}}


BALL = {"Nb": None, "Kb": None, "delta0": None, "r_i": None, "R_o": None, "ring": None}


def paper_cross_coupled(sweep):
    brg = dict(BALL, type="linear", speeds=[0, 3000], kxx=2e7, kyy=2e7, kxy=[0, 4e6],
               kyx=[0, -4e6], cxx=2000, cyy=2000)
    return {"analysis": "campbell",
            "model": {"bearings": {"bearing1": brg, "bearing2": brg}}, "sweep": sweep}


def test_rigid_rotor_thresholds_are_where_q_equals_c_w():
    c = rotor_result(rigid(1.6 * C * W))["campbell"]
    th = c["stability_thresholds"]
    check(len(th) == 2, th)
    for t, want, onset in zip(th, (1250.0, 2750.0), (True, False)):
        check(t["refined"] and t["whirl"] == "forward" and t["onset"] == onset, t)
        check(abs(t["speed"] - want) <= 5e-6 * want, ("threshold", t["speed"], want))
        check(abs(t["freq"] - W) <= 1e-5 * W, ("frequency", t["freq"], W))
        check(t["whirl_index"] > 0.99, t)
    print("measured: rigid rotor thresholds %.6f (onset), %.6f rad/s against 1250, 2750 "
          "(q = c w, w = %.4f rad/s): %.1e, %.1e" % (
              th[0]["speed"], th[1]["speed"], W, abs(th[0]["speed"] / 1250 - 1),
              abs(th[1]["speed"] / 2750 - 1)))


def branch_zeta(doc, mode_freq):
    """The damping ratio of the forward mode nearest mode_freq at each speed
    of a Campbell document."""
    c = doc["campbell"]
    out = []
    for i in range(len(c["speeds"])):
        best = min((m for m in c["modes"] if m["freq"][i] is not None and m["whirl_index"][i] > 0),
                   key=lambda m: abs(m["freq"][i] - mode_freq))
        out.append(best["zeta"][i])
    return out


def test_paper_rotor_threshold_brackets_the_sign_change():
    doc = rotor_result(paper_cross_coupled({"from": 0, "to": 3000, "step": 100}))
    c = doc["campbell"]
    th = c["stability_thresholds"]
    check(len(th) == 1 and th[0]["onset"] and th[0]["refined"], th)
    t = th[0]
    zeta = c["modes"][t["mode"]]["zeta"]
    s = c["speeds"]
    i = max(k for k in range(len(s)) if s[k] < t["speed"])
    check(zeta[i] > 0 > zeta[i + 1], (s[i], zeta[i], s[i + 1], zeta[i + 1]))
    lin = s[i] + zeta[i] / (zeta[i] - zeta[i + 1]) * (s[i + 1] - s[i])
    eps = 1e-8
    near = rotor_result(paper_cross_coupled({"values": [t["speed"] * (1 - eps),
                                                        t["speed"] * (1 + eps)]}))
    zb, za = branch_zeta(near, t["freq"])
    print("measured: paper rotor on cross-coupled bearings: onset at %.6f rad/s (mode %d, "
          "%s, %.3f rad/s); zeta %.2e / %.2e at -/+ %g of it; the 100 rad/s grid's "
          "interpolation %.3f rad/s (%.1e off)" % (
              t["speed"], t["mode"], t["whirl"], t["freq"], zb, za, eps, lin,
              abs(lin / t["speed"] - 1)))
    check(zb > 0 > za, ("no sign change at the threshold", zb, za))
    check(abs(lin / t["speed"] - 1) > 1e2 * eps, ("the interpolation is already as good", lin))


def test_stable_and_undamped_rotors_have_none():
    paper = rotor_result({"analysis": "campbell", "sweep": {"from": 0, "to": 3000, "step": 100}})
    check(paper["campbell"]["stability_thresholds"] == [], paper["campbell"]["stability_thresholds"])
    und = rotor_result(rigid(0.0, c=0.0))["campbell"]
    zmax = max(abs(z) for m in und["modes"] for z in m["zeta"] if z is not None)
    check(und["stability_thresholds"] == [], (und["stability_thresholds"], zmax))
    print("measured: undamped rotor |zeta| up to %.1e (rounding), no threshold" % zmax)


def refined_paper(nsub, beta_i):
    """The paper rotor with each element cut into nsub and the shaft's
    internal damping beta_i (docs/model.md s3)."""
    paper = json.loads(subprocess.run([ROTOR, "preset", "paper"], capture_output=True,
                                      check=True).stdout)
    els = [dict(e, L=e["L"] / nsub) for e in paper["shaft"]["elements"] for _ in range(nsub)]
    paper["shaft"]["elements"] = els
    paper["shaft"]["internal_damping"] = beta_i
    for part in ("disks", "bearings"):
        for v in paper[part].values():
            v["node"] = 1 + (v["node"] - 1) * nsub
    return paper


def test_fine_mesh_mildly_unstable_mode():
    """128 elements (516 DOF) and Rayleigh damping: LAPACK's error bound
    for the first forward root is above 6.7e-4 here, its measured rounding
    4e-7.  On a 10 rad/s sweep that ends just past the threshold (last zeta
    -3.7e-4) the threshold is found, at the 4-element mesh's speed to 2e-5
    (the fine mesh's own rounding: zeta's over its slope)."""
    sweep = {"from": 1330, "to": 1370, "step": 10}
    coarse = rotor_result({"analysis": "campbell", "preset": "none",
                           "model": refined_paper(1, 2e-4), "sweep": sweep})
    fine = rotor_result({"analysis": "campbell", "preset": "none",
                         "model": refined_paper(32, 2e-4), "sweep": sweep}, timeout=300)
    tc, tf = coarse["campbell"]["stability_thresholds"], fine["campbell"]["stability_thresholds"]
    zeta = fine["campbell"]["modes"][tf[0]["mode"]]["zeta"] if tf else None
    print("measured: paper rotor, internal damping 2e-4 s: threshold %s rad/s at 4 elements, "
          "%s at 128 (zeta over the sweep %s)" % (
              [round(t["speed"], 4) for t in tc], [round(t["speed"], 4) for t in tf], zeta))
    check(len(tc) == 1 and len(tf) == 1 and tf[0]["onset"] and tf[0]["whirl"] == "forward", tf)
    check(zeta[-1] < 0 and abs(zeta[-1]) < 5e-4, zeta)
    check(abs(tf[0]["speed"] / tc[0]["speed"] - 1) < 2e-5, (tf, tc))


def test_csv_table_holds_the_documents_numbers():
    doc = rotor_result(rigid(1.6 * C * W))
    rows = rotor_csv(doc, "campbell_thresholds")
    check(rows[0] == ["threshold", "speed [rad/s]", "mode", "freq [rad/s]", "whirl",
                      "whirl_index", "onset", "refined"], rows[0])
    th = doc["campbell"]["stability_thresholds"]
    check(len(rows) == 1 + len(th), rows)
    for i, (row, t) in enumerate(zip(rows[1:], th)):
        check(int(row[0]) == i and float(row[1]) == t["speed"] and int(row[2]) == t["mode"] and
              float(row[3]) == t["freq"] and row[4] == t["whirl"] and
              float(row[5]) == t["whirl_index"] and row[6] == str(t["onset"]).lower() and
              row[7] == str(t["refined"]).lower(), (row, t))


if __name__ == "__main__":
    sys.exit(run_tests([f for n, f in sorted(globals().items())
                        if n.startswith("test_") and callable(f)]))
