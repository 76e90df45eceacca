"""The shaft's internal (rotating) damping (docs/model.md s3, docs/api.md
`internal_damping`): the material's viscous damping beta_i K_e acts on the
strain rate seen in the rotating frame, -beta_i K_e (v - W J x) in the
fixed one, and destabilises the forward whirl above a critical speed.

Checked through build/rotor run, on a Jeffcott rotor (a 10 kg disk at the
middle of a light shaft, pinned on stiff bearings; shaft stiffness k =
48 EI / L^3, external damping c_e = alpha m from the Rayleigh alpha M,
internal c_i = beta_i k):
- the Campbell's stability threshold is the classical W = w (1 + c_e / c_i),
  w^2 = k / m, forward;
- on isotropic supports the unbalance response is the same with and without
  it (a synchronous circular whirl does not strain the shaft in its own
  frame), to rounding; on anisotropic ones it is not;
- the time response (Newmark) on anisotropic supports settles on the
  frequency-domain unbalance response;
- above the threshold the free whirl grows at the rate of the Campbell's
  eigenvalue, -zeta |lambda|;
- the request: a negative value is refused with its pointer, the
  normalised form leaves it out at 0 (the request hashes of models without
  it hold), it can be swept.

Stdlib only; prints "N passed, N failed" last.
"""
import json
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import check, rotor_result, rotor_validate, run as run_tests  # noqa: E402

E, R, L, MD, ALPHA, BETA_I = 2.1e11, 0.01, 0.5, 10.0, 2.0, 1e-4
K_S = 48 * E * math.pi * R ** 4 / 4 / L ** 3
W_N = math.sqrt(K_S / MD)
THRESHOLD = W_N * (1 + ALPHA * MD / (BETA_I * K_S))


def model(beta_i=BETA_I, kx=1e12, ky=1e12, e=0.0, g=0.0):
    """The Jeffcott rotor: a light shaft (rho 1e-3) of two elements, the disk
    at the middle node, 1 kg point masses (no inertia to speak of) on the
    bearing nodes so that no DOF is massless."""
    brg = {"type": "linear", "kxx": kx, "kyy": ky, "cxx": 0, "cyy": 0}
    shaft = {"E": E, "rho": 1e-3, "elements": [{"L": L / 2, "R": R}] * 2}
    if beta_i:
        shaft["internal_damping"] = beta_i
    return {"shaft": shaft,
            "disks": {"d": {"node": 2, "m": MD, "Id": 0.1, "Ip": 0.2, "e": e},
                      "e1": {"node": 1, "m": 1.0, "Id": 1e-6, "Ip": 0.0},
                      "e3": {"node": 3, "m": 1.0, "Id": 1e-6, "Ip": 0.0}},
            "bearings": {"b1": dict(brg, node=1), "b2": dict(brg, node=3)},
            "damping": {"alpha": ALPHA, "beta": 0}, "g": g}


def request(analysis, md, **kw):
    return dict({"analysis": analysis, "preset": "none", "model": md,
                 "output": {"nodes": ["d"]}}, **kw)


def test_threshold_is_w_times_one_plus_ce_over_ci():
    c = rotor_result(request("campbell", model(), sweep={"from": 0, "to": 600, "step": 50}))
    th = c["campbell"]["stability_thresholds"]
    check(len(th) == 1 and th[0]["onset"] and th[0]["whirl"] == "forward" and th[0]["refined"], th)
    rel = abs(th[0]["speed"] / THRESHOLD - 1)
    print("measured: threshold %.4f rad/s against w (1 + c_e / c_i) = %.4f (%.1e; w %.4f, "
          "its frequency there %.4f)" % (th[0]["speed"], THRESHOLD, rel, W_N, th[0]["freq"]))
    check(rel <= 1e-5 and abs(th[0]["freq"] / W_N - 1) <= 1e-5, (th, THRESHOLD, W_N))
    # without it the rotor is stable at every speed
    none = rotor_result(request("campbell", model(0), sweep={"from": 0, "to": 600, "step": 50}))
    check(none["campbell"]["stability_thresholds"] == [], none["campbell"]["stability_thresholds"])


def unbalance(beta_i, kx, ky, speeds):
    u = rotor_result(request("unbalance_response", model(beta_i, kx, ky, e=1e-5),
                             sweep={"values": speeds}))
    return u["unbalance_response"]["lines"][0]["nodes"][0]


def test_synchronous_whirl_is_untouched_on_isotropic_supports():
    speeds = [100, 200, 300]
    worst = 0.0
    for key in ("x_amp", "y_amp", "x_phase", "y_phase"):
        a, b = unbalance(BETA_I, 1e12, 1e12, speeds)[key], unbalance(0, 1e12, 1e12, speeds)[key]
        worst = max(worst, max(abs(p - q) / max(abs(q), 1e-300) for p, q in zip(a, b)))
    an, bn = unbalance(BETA_I, 1e6, 3e6, speeds), unbalance(0, 1e6, 3e6, speeds)
    aniso = max(abs(p / q - 1) for p, q in zip(an["x_amp"], bn["x_amp"]))
    print("measured: isotropic supports, with and without internal damping: %.1e apart; "
          "anisotropic: %.1e" % (worst, aniso))
    check(worst <= 1e-12, worst)
    check(aniso > 1e-3, aniso)


def test_time_response_settles_on_the_frequency_domain():
    speed = 300.0
    n = unbalance(BETA_I, 1e6, 3e6, [speed])
    r = rotor_result(request("response", model(BETA_I, 1e6, 3e6, e=1e-5), speed=speed,
                             solver={"transient_revs": 300, "record_revs": 16}))
    o = r["orbit"][0]
    ax, ay = (max(o["x"]) - min(o["x"])) / 2, (max(o["y"]) - min(o["y"])) / 2
    ex, ey = abs(ax / n["x_amp"][0] - 1), abs(ay / n["y_amp"][0] - 1)
    print("measured: Newmark orbit semi-axes %.6e, %.6e m against the phasors' %.6e, %.6e "
          "(%.1e, %.1e)" % (ax, ay, n["x_amp"][0], n["y_amp"][0], ex, ey))
    check(ex < 2e-3 and ey < 2e-3, (ex, ey))


def test_free_whirl_grows_at_the_eigenvalues_rate_above_the_threshold():
    """No unbalance, gravity on: the run starts from the sag at rest, and the
    forward mode, unstable at 400 rad/s, grows out of it.  Its growth over
    the record (peak-to-peak of x over one period of the whirl, at the
    record's two ends) against Campbell's -Re(lambda) at that speed."""
    speed = 400.0
    md = model(g=9.81)
    c = rotor_result(request("campbell", md, sweep={"values": [speed]}))["campbell"]
    fw = [m for m in c["modes"] if m["whirl"] == "forward" and abs(m["freq"][0] / W_N - 1) < 0.1]
    check(len(fw) == 1 and fw[0]["zeta"][0] < 0, c["modes"][:2])
    z, f = fw[0]["zeta"][0], fw[0]["freq"][0]
    sigma = -z * f / math.sqrt(1 - z * z)   # -Re(lambda), |lambda| = f / sqrt(1 - zeta^2)
    r = rotor_result(request("response", md, speed=speed,
                             output={"nodes": ["d"], "max_points": 1000000},
                             solver={"transient_revs": 40, "record_revs": 64}))
    o = r["orbit"][0]
    t, x = o["t"], o["x"]
    tv = 2 * math.pi / f

    def p2p(t0):
        v = [xx for tt, xx in zip(t, x) if t0 <= tt < t0 + tv]
        return max(v) - min(v)

    t0, t1 = t[0], t[-1] - tv
    got = math.log(p2p(t1) / p2p(t0)) / (t1 - t0)
    print("measured: growth %.4f 1/s over the record against Campbell's %.4f (zeta %.5f at %g "
          "rad/s): %.1e" % (got, sigma, z, speed, abs(got / sigma - 1)))
    check(abs(got / sigma - 1) < 0.02, (got, sigma))


def test_request_validation_normal_form_and_sweep():
    rc, _, err = rotor_validate(request("campbell", model(-1e-4), sweep={"values": [100]}))
    check(rc != 0 and '"pointer":"/model/shaft/internal_damping"' in err, err)
    rc, out, _ = rotor_validate(request("campbell", model(0), sweep={"values": [100]}))
    check(rc == 0 and "internal_damping" not in out, out)
    rc, out, _ = rotor_validate(request("campbell", model(), sweep={"values": [100]}))
    check(rc == 0 and json.loads(out)["model"]["shaft"]["internal_damping"] == BETA_I, out)
    # a sweep of the member reaches the model: on anisotropic supports each
    # point's 1x amplitude is the unbalance response's for its beta_i
    speed = 300.0
    w = rotor_result(request("waterfall", model(BETA_I, 1e6, 3e6, e=1e-5), speed=speed,
                             solver={"transient_revs": 300, "record_revs": 16},
                             sweep={"param": "shaft.internal_damping", "values": [0, 1e-4]}))
    wf = w["waterfall"]
    check(wf["param"] == "shaft.internal_damping" and wf["values"] == [0, 1e-4], wf.get("values"))
    k = min(range(len(wf["order"])), key=lambda i: abs(wf["order"][i] - 1))
    key = "amp_y" if "amp_y" in wf else "amp_x"
    got = [wf[key][i][k] for i in range(2)]
    want = [unbalance(b, 1e6, 3e6, [speed])[key.replace("amp_", "") + "_amp"][0]
            for b in wf["values"]]
    print("measured: swept internal_damping 0, 1e-4: 1x amplitudes %s against %s" % (got, want))
    # Newmark's period error is 3e-4 at 256 steps/rev; the two differ by 1.3e-3
    check(all(abs(g / v - 1) < 6e-4 for g, v in zip(got, want)), (got, want))
    check(abs(got[1] / got[0] - 1) > 1e-3, got)


if __name__ == "__main__":
    sys.exit(run_tests([f for n, f in sorted(globals().items())
                        if n.startswith("test_") and callable(f)]))
