"""What a job may cost (issue 17, finding 4), against the real build/rotord:
requests within every count limit but over the estimated cost are refused
before they are accepted (400, naming the members to shrink, with the
estimate), and the paper's cases still pass.  With ATTACK=1 (make attack)
it also runs the largest response the caps accept and records rotord's
peak memory, and what it holds after the job.

Stdlib only; prints "N passed, N failed" last.
"""
import os
import re
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import BUILD, Daemon, check, run_with_daemon  # noqa: E402

ROTORD = os.path.join(BUILD, "rotord")
LONG = os.environ.get("ATTACK") == "1"
D = None

ELEMENTS_256 = [{"L": 0.52 / 256, "R": 0.025, "r": 0.0}] * 256
DISKS_16 = {"disk%d" % k: {"node": 2 + k * 15, "m": 2.0, "Id": 0.001, "Ip": 0.002, "e": 1e-5,
                           "phase": 0.0, "rub": {"delta": 2.5e-5, "k_o": 6.5e7, "mu": 0.02,
                                                 "stator": "rest"}} for k in range(1, 17)}
BIG_MODEL = {"shaft": {"elements": ELEMENTS_256}, "disks": DISKS_16,
             "bearings": {"bearing2": {"node": 257}}}

BOMBS = {
    # 16 output nodes x 4096 steps/rev x 256 revs, max_points 1e6, order 999
    "result bomb": ({"analysis": "response",
                     "output": {"nodes": ["node1", "node2", "node3", "node4", "node5",
                                          "ring1", "ring2"],
                                "max_points": 1000000, "spectrum_max_order": 999},
                     "solver": {"steps_per_rev": 4096, "record_revs": 256}},
                    ["/output", "/solver"], ["max_points", "spectrum_max_order"]),
    # 256 elements, 16 rubbing disks, a million revolutions' worth of steps
    "work bomb": ({"analysis": "response", "model": BIG_MODEL,
                   "rub": {d: True for d in DISKS_16},
                   "solver": {"steps_per_rev": 1024, "transient_revs": 100000}},
                  ["/solver"], ["CPU-seconds", "transient_revs"]),
    # Campbell of the 256-element model: (2n)^3 per speed, 1000 speeds
    "campbell bomb": ({"analysis": "campbell",
                       "model": {"shaft": {"elements": ELEMENTS_256},
                                 "bearings": {"bearing2": {"node": 257}}},
                       "sweep": {"param": "speed", "from": 0, "to": 1998, "step": 2}},
                      ["/sweep", "/model/shaft/elements"], ["CPU-seconds", "cannot be cancelled"]),
}


def test_bombs_within_the_count_limits_are_refused_with_the_estimate():
    for name, (req, pointers, words) in BOMBS.items():
        s, h, doc = D.json("POST", "/v1/jobs", req)
        msgs = {e["pointer"]: e["message"] for e in (doc or {}).get("errors", [])}
        print("budget: %s: %s %s" % (name, s, msgs if s == 400 else doc.get("id")))
        if s == 202:
            D.json("DELETE", "/v1/jobs/" + doc["id"])
        check(s == 400, "%s accepted: %s" % (name, s))
        for p in pointers:
            check(p in msgs, "%s: no error at %s: %s" % (name, p, msgs))
        text = " ".join(msgs.values())
        for w in words:
            check(w in text, "%s: the message does not name %r: %s" % (name, w, text))
        check(re.search(r"\d+ (CPU-seconds|MB)|about \d", text), "no estimate: %s" % text)


def test_the_paper_cases_are_accepted():
    for req in ({"analysis": "response", "attitude": "pitch", "G": 5,
                 "rub": {"disk1": True, "disk2": True}},
                {"analysis": "bifurcation"}, {"analysis": "waterfall"},
                {"analysis": "campbell"}, {"analysis": "unbalance_response"},
                {"analysis": "bifurcation", "sweep": {"param": "speed", "from": 500, "to": 3000,
                                                       "step": 1.3}}):
        s, h, doc = D.json("POST", "/v1/validate", req)
        check(s == 200, "%s refused: %s" % (req, doc))


def vm(pid, field):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1]) // 1024
    return -1


def test_largest_accepted_response_peak_memory():
    """ATTACK=1 only (about 20 s of CPU): the largest response the result
    cap accepts, run by rotord; its peak memory and what is held after."""
    if not LONG:
        print("budget: largest accepted job: run with ATTACK=1 (make attack)")
        return
    req = {"analysis": "response", "output": {"max_points": 1000000,
                                              "spectrum_max_order": 999},
           "solver": {"steps_per_rev": 4096, "record_revs": 128}}
    s, h, doc = D.json("POST", "/v1/validate", req)
    check(s == 200, "the largest accepted case is refused: %s" % doc)
    over = dict(req, solver={"steps_per_rev": 4096, "record_revs": 192})
    s, h, doc = D.json("POST", "/v1/validate", over)
    check(s == 400, "a case past the cap is accepted")
    before = vm(D.proc.pid, "VmRSS")
    job = D.submit(req)
    done = D.wait_status(job["id"], timeout=600)
    check(done["status"] == "successful", done)
    s, h, b = D.http("GET", "/v1/jobs/%s/result" % job["id"])
    time.sleep(0.5)
    print("budget: largest accepted response (max_points 1e6, order 999, 4096 x 128): result "
          "%.1f MB; rotord VmHWM %d MB, VmRSS %d MB before, %d MB after" %
          (len(b) / 1e6, vm(D.proc.pid, "VmHWM"), before, vm(D.proc.pid, "VmRSS")))
    check(vm(D.proc.pid, "VmHWM") < 1100, "peak memory over the 1 GiB cap")


TESTS = [test_bombs_within_the_count_limits_are_refused_with_the_estimate,
         test_the_paper_cases_are_accepted, test_largest_accepted_response_peak_memory]


def main():
    global D
    D = Daemon(ROTORD, args=["--workers", "1"])
    return run_with_daemon(TESTS, D)


if __name__ == "__main__":
    sys.exit(main())
