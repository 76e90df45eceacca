"""The static equilibrium (docs/model.md s6) where Newton's step finds no
descent: twin-spool with its hp bearing cross-coupled (k_xy = -k_yx =
1.25e7 N/m) reaches a state at which the tangent (the inter-shaft ball
bearing nearly free) sends the plain step far off, and its line search
finds nothing better; the step of the tangent with soft springs on the
connections descends. Before that fallback this request failed after 100
iterations at a residual of 5.9e4 N.

Checked through build/rotor run: the run succeeds and its static bearing
loads carry the disks' weight (the bearings to ground; the inter-shaft
bearing's load is internal) to 1e-9, with no net horizontal load.

Stdlib only; prints "N passed, N failed" last.
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import check, rotor_result, run as run_tests  # noqa: E402


def test_cross_coupled_twin_spool_reaches_equilibrium():
    req = {"analysis": "response", "preset": "twin-spool", "speed": 100,
           "model": {"bearings": {"bearing3": {"kxx": 1.75e8, "kyy": 1.4e8, "kxy": 1.25e7,
                                               "kyx": -1.25e7}}},
           "solver": {"transient_revs": 1, "record_revs": 8}}
    doc = rotor_result(req)
    m = doc["request"]["model"]
    weight = m["g"] * sum(d["m"] for d in m["disks"].values())
    check(m.get("shaft_gravity") is False, m.get("shaft_gravity"))
    ground = [b for name, b in doc["model"]["bearing_loads"].items()
              if "between" not in m["bearings"][name]]
    fy, fx = sum(b["y"] for b in ground), sum(b["x"] for b in ground)
    print("measured: ground bearings carry %.9g N of the disks' %.9g N (x: %.1e N)"
          % (fy, weight, fx))
    check(abs(fy / weight - 1) <= 1e-9 and abs(fx) <= 1e-9 * weight, (fy, fx, weight))


if __name__ == "__main__":
    sys.exit(run_tests([f for n, f in sorted(globals().items())
                        if n.startswith("test_") and callable(f)]))
