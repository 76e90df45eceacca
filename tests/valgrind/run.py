"""make valgrind: memcheck on the CLI and one rotord session.

Runs under `valgrind --leak-check=full --error-exitcode=99` (definite and
indirect leaks count as errors; suppressions in tests/valgrind/rotor.supp):
  rotor preset paper; rotor validate (good, bad); rotor run (response,
  2-point sweep on 2 threads, a diverging run, the linear analyses: an
  unbalance response on two spools and one with separation margins, a
  Campbell over a bearing table, one on conical elements and one with
  internal damping and its stability threshold, a response with it, a
  critical speed map, a frequency response with its peak); and rotord: start, submit a
  small job, wait, fetch the result, a bad request, validate, metrics, an
  SSE stream, SIGTERM; it must exit 0.
Each line: "PASS|FAIL name (exit code, seconds)"; the last "N passed, N failed".
Usage: python3 tests/valgrind/run.py [BUILD_DIR]
"""
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "fake"))
from harness import Daemon  # noqa: E402

BUILD = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else "build")
VG = ["valgrind", "--leak-check=full", "--show-leak-kinds=definite,indirect",
      "--errors-for-leak-kinds=definite,indirect", "--error-exitcode=99",
      "--num-callers=30", "--suppressions=" + os.path.join(HERE, "rotor.supp")]
SOLVER = {"transient_revs": 2, "record_revs": 8, "steps_per_rev": 16}
RESPONSE = {"analysis": "response", "speed": 2400, "attitude": "pitch", "G": 2,
            "rub": {"disk1": True, "disk2": True}, "solver": SOLVER}
SWEEP = {"analysis": "bifurcation", "sweep": {"param": "speed", "values": [1200, 2400]},
         "solver": SOLVER}
UNBALANCE = {"analysis": "unbalance_response", "preset": "twin-spool",
             "sweep": {"param": "speed", "values": [0, 900]},
             "output": {"nodes": ["disk1", "hp.node2"]}}
# a Campbell over a bearing table (PCHIP): each speed its own system, and
# the crossings' root finds
with open(os.path.join(HERE, "..", "..", "examples", "campbell-bearing-table.json")) as f:
    TABLE = json.load(f)
TABLE["sweep"] = {"param": "speed", "from": 300, "to": 500, "step": 100}
# a critical speed map of the twin-spool rig: its ball bearings become
# springs, the inter-shaft one is left as it is
CRITICAL = {"analysis": "critical_speed_map", "preset": "twin-spool",
            "sweep": {"values": [1e6, 1e8], "speeds": {"from": 0, "to": 2000, "step": 250}}}
# three frequencies around the first mode: a peak found between them
FREQUENCY = {"analysis": "frequency_response", "speed": 0,
             "sweep": {"values": [300, 560, 900], "input": "disk2.y"},
             "output": {"nodes": ["disk1", "ring1"]}}
# resonance peaks refined between the speeds, with separation margins
MARGINS = {"analysis": "unbalance_response", "sweep": {"param": "speed", "values": [300, 560, 900]},
           "output": {"operating_speeds": [800, 1500]}}
# conical Timoshenko elements (the flexibility's stiffness), shaft gravity
CONICAL = {"analysis": "campbell", "preset": "none", "sweep": {"values": [0, 1000]},
           "model": {"shaft": {"E": 2.1e11, "rho": 7800, "beam": "timoshenko",
                               "elements": [{"L": 0.125, "R": 0.05 - 0.01 * i, "r": 0.005,
                                             "R_end": 0.04 - 0.01 * i, "r_end": 0.0}
                                            for i in range(4)]},
                     "disks": {"d": {"node": 3, "m": 5, "Id": 0.01, "Ip": 0.02}},
                     "bearings": {b: {"type": "linear", "node": n, "kxx": 1e7, "kyy": 1e7,
                                      "cxx": 100, "cyy": 100}
                                  for b, n in (("b1", 1), ("b2", 5))},
                     "damping": {"zeta1": 0.01, "zeta2": 0.02}, "g": 9.81,
                     "shaft_gravity": True}}
# internal shaft damping: the paper rotor's first forward mode unstable
# above 1362.8 rad/s, its threshold's ends checked against their measured
# rounding; and a time response with it
INTERNAL = {"analysis": "campbell", "model": {"shaft": {"internal_damping": 2e-4}},
            "sweep": {"from": 1340, "to": 1370, "step": 10}}
INTERNAL_RUN = {"analysis": "response", "speed": 1000, "solver": SOLVER,
                "model": {"shaft": {"internal_damping": 2e-4}}}
# linearised about the operating point in a pull-up on dampers: two speeds
# with their operating points, and at G = 10 two that fail (the rings at
# their clearance); the Campbell over a bearing table likewise (a system
# per speed)
_SFD = {"R": 0.06477, "L": 0.02286, "c": 7.62e-5, "mu": 0.02797, "cavitation": "pi", "k": 2.5e7}
LOADED = {"analysis": "campbell", "attitude": "pitch", "G": 5, "linearisation": "loaded",
          "model": {"bearings": {b: {"ring": {"k": 0, "c": 0, "sfd": _SFD}}
                                 for b in ("bearing1", "bearing2")}},
          "sweep": {"values": [500, 1500]}}
LOADED_FAILED = dict(LOADED, G=10)
LOADED_TABLE = dict(TABLE, attitude="yaw", G=3, linearisation="loaded")
# the frequency response's one operating point (solved with the sweep, its
# failure every frequency's at G = 10) and the unbalance response's kept
# with each speed's result (its peak's trials solve their own)
LOADED_FREQUENCY = dict(LOADED, analysis="frequency_response", speed=1500,
                        sweep={"values": [300, 560, 900], "input": "disk2.y"})
LOADED_FREQUENCY_FAILED = dict(LOADED_FREQUENCY, G=10)
LOADED_UNBALANCE = dict(MARGINS, attitude="pitch", G=5, linearisation="loaded",
                        sweep={"param": "speed", "values": [300, 590, 900]})
DIVERGE = {"analysis": "response", "speed": 2400, "rub": {"disk1": True, "disk2": True},
           "model": {"disks": {"disk1": {"rub": {"mu": 0.3}}}},
           "solver": {"transient_revs": 50, "record_revs": 16, "steps_per_rev": 64}}
ENV = dict(os.environ, OPENBLAS_NUM_THREADS="1")
results = []


def record(name, ok, detail):
    results.append(ok)
    print("%s %s (%s)" % ("PASS" if ok else "FAIL", name, detail))
    sys.stdout.flush()


def cli(name, args, want_rc, stdin=None):
    t0 = time.time()
    p = subprocess.run(VG + [os.path.join(BUILD, "rotor")] + args, input=stdin,
                       capture_output=True, env=ENV, timeout=600)
    ok = p.returncode == want_rc
    record(name, ok, "exit %d, want %d, %.1f s" % (p.returncode, want_rc, time.time() - t0))
    if not ok:
        print(p.stderr.decode(errors="replace")[-4000:])


def write(doc):
    f = tempfile.NamedTemporaryFile("w", suffix=".json", delete=False)
    json.dump(doc, f)
    f.close()
    return f.name


def daemon_session():
    t0 = time.time()
    # Daemon runs "<binary> --listen ... --data ..."; the binary is a
    # wrapper that puts valgrind in front of rotord.
    wrapper = tempfile.NamedTemporaryFile("w", suffix=".sh", delete=False)
    wrapper.write("#!/bin/sh\nexec %s %s \"$@\" --workers 1\n" % (
        " ".join("'%s'" % a for a in VG), os.path.join(BUILD, "rotord")))
    wrapper.close()
    os.chmod(wrapper.name, 0o755)
    d = Daemon(wrapper.name, token="vg-token-1", env={"OPENBLAS_NUM_THREADS": "1"})
    problems = []
    try:
        d.start(timeout=120)
        job = d.submit(RESPONSE)
        done = d.wait_status(job["id"], timeout=300)
        if done["status"] != "successful":
            problems.append("job %s" % done["status"])
        s, h, b = d.http("GET", "/v1/jobs/%s/result" % job["id"], timeout=60)
        if s != 200:
            problems.append("result %d" % s)
        s, h, b = d.http("GET", "/v1/jobs/%s/events" % job["id"], timeout=60)
        if s != 200 or b"event: end" not in b:
            problems.append("events %d" % s)
        s, h, b = d.http("POST", "/v1/jobs", {"analysis": "nope"})
        if s != 400:
            problems.append("bad request %d" % s)
        s, h, b = d.http("POST", "/v1/validate", RESPONSE)
        if s != 200:
            problems.append("validate %d" % s)
        for path in ("/metrics", "/healthz", "/v1/presets/paper", "/v1/jobs?limit=5"):
            s, h, b = d.http("GET", path, timeout=60)
            if s != 200:
                problems.append("%s %d" % (path, s))
        # the connection gate (server/gate.c): heads it answers itself, one
        # left half way (closed by the client), a chunked body (411)
        for raw, want in ((b"GET /v1/jobs HTTP/1.1\r\nHost: x\r\nnocolon\r\n\r\n", b" 400 "),
                          (b"GET / HTTP/1.1\r\nX-Big: " + b"x" * 20000 + b"\r\n\r\n", b" 431 "),
                          (b"GET / HTTP/2.0\r\n\r\n", b" 505 "),
                          (b"POST /v1/validate HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer "
                           b"vg-token-1\r\nContent-Type: application/json\r\n"
                           b"Transfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n", b" 411 "),
                          (b"GET /v1/jobs HTTP/1.1\r\nHo", b"")):
            c = socket.create_connection(("127.0.0.1", d.port), timeout=60)
            c.sendall(raw)
            c.shutdown(socket.SHUT_WR)
            got = b""
            while True:
                part = c.recv(65536)
                if not part:
                    break
                got += part
            c.close()
            if want not in got.split(b"\r\n", 1)[0] + b" " or \
                    (want and b"application/problem+json" not in got):
                problems.append("gate: %r answered %r" % (raw[:30], got[:60]))
        fail = d.submit(DIVERGE)
        if d.wait_status(fail["id"], timeout=300)["status"] != "failed":
            problems.append("diverging job did not fail")
        d.signal(signal.SIGTERM)
        rc = d.wait_exit(300)
    except Exception as e:  # noqa: BLE001 - any failure is this case's
        problems.append("%s: %s" % (type(e).__name__, e))
        d.kill()
        rc = d.proc.returncode if d.proc else -1
    ok = rc == 0 and not problems
    record("rotord session (submit, result, SSE, 400, validate, metrics, bad heads, "
           "failed job, SIGTERM)",
           ok, "exit %s, %.1f s%s" % (rc, time.time() - t0,
                                      "; " + ", ".join(problems) if problems else ""))
    if not ok:
        print("\n".join(d.lines[-80:]))
    d.tmp.cleanup()
    os.unlink(wrapper.name)


def main():
    if subprocess.run(["valgrind", "--version"], capture_output=True).returncode != 0:
        print("SKIP: valgrind not installed\n0 passed, 0 failed")
        return 0
    req, bad, sweep, div = write(RESPONSE), write({"analysis": "response", "G": -1}), \
        write(SWEEP), write(DIVERGE)
    unb, tab, crit, frq = write(UNBALANCE), write(TABLE), write(CRITICAL), write(FREQUENCY)
    mar, con = write(MARGINS), write(CONICAL)
    inter, inrun = write(INTERNAL), write(INTERNAL_RUN)
    loaded, lfail, ltab = write(LOADED), write(LOADED_FAILED), write(LOADED_TABLE)
    lfrq, lffail, lunb = write(LOADED_FREQUENCY), write(LOADED_FREQUENCY_FAILED), \
        write(LOADED_UNBALANCE)
    try:
        cli("rotor preset paper", ["preset", "paper"], 0)
        cli("rotor validate (good)", ["validate", req], 0)
        cli("rotor validate (bad, exit 2)", ["validate", bad], 2)
        cli("rotor validate - (stdin)", ["validate", "-"], 0, json.dumps(RESPONSE).encode())
        cli("rotor run response", ["run", req, "-o", os.devnull], 0)
        cli("rotor run 2-point sweep on 2 threads", ["run", sweep, "--threads", "2", "-o",
                                                     os.devnull], 0)
        cli("rotor run diverging (exit 1)", ["run", div], 1)
        cli("rotor run unbalance response, two spools", ["run", unb, "--threads", "2", "-o",
                                                         os.devnull], 0)
        cli("rotor run Campbell over a bearing table", ["run", tab, "--threads", "2", "-o",
                                                        os.devnull], 0)
        cli("rotor run critical speed map, two spools", ["run", crit, "--threads", "2", "-o",
                                                         os.devnull], 0)
        cli("rotor run frequency response at rest, its peak", ["run", frq, "-o", os.devnull], 0)
        cli("rotor run unbalance peaks with separation margins", ["run", mar, "-o", os.devnull],
            0)
        cli("rotor run Campbell on conical Timoshenko elements", ["run", con, "-o", os.devnull],
            0)
        cli("rotor run Campbell with internal damping, its stability threshold",
            ["run", inter, "-o", os.devnull], 0)
        cli("rotor run response with internal damping", ["run", inrun, "-o", os.devnull], 0)
        cli("rotor run Campbell about the operating point, dampers", ["run", loaded, "-o",
                                                                      os.devnull], 0)
        cli("rotor run Campbell about the operating point, every speed failing",
            ["run", lfail, "-o", os.devnull], 0)
        cli("rotor run Campbell about the operating point over a bearing table",
            ["run", ltab, "--threads", "2", "-o", os.devnull], 0)
        cli("rotor run frequency response about the operating point, its peaks",
            ["run", lfrq, "--threads", "2", "-o", os.devnull], 0)
        cli("rotor run frequency response about an operating point that fails",
            ["run", lffail, "-o", os.devnull], 0)
        cli("rotor run unbalance response about the operating point, its peaks",
            ["run", lunb, "--threads", "2", "-o", os.devnull], 0)
        daemon_session()
    finally:
        for f in (req, bad, sweep, div, unb, tab, crit, frq, mar, con, inter, inrun, loaded,
                  lfail, ltab, lfrq, lffail, lunb):
            os.unlink(f)
    failed = results.count(False)
    print("%d passed, %d failed" % (len(results) - failed, failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
