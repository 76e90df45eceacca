#!/usr/bin/env python3
"""Figure 3 and 4b of make bench: the daemon's overhead on the paper's
response case against `rotor run` of it, wrk on GET /v1/jobs/{id} with idle
and with busy workers, and rotord's RSS idle and during a sweep.

Usage: daemon.py URL BUILD_DIR ROTORD_PID WRK_SECONDS (run by bench/run.sh).
Standard library only; prints a table and one JSON line."""
import json
import re
import subprocess
import sys
import tempfile
import time
import urllib.request

URL, BUILD, PID, SECONDS = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
CASE = {"analysis": "response", "speed": 2400, "attitude": "pitch", "G": 5,
        "rub": {"disk1": True, "disk2": True}}


def http(method, path, body=None):
    data = json.dumps(body).encode() if body is not None else None
    req = urllib.request.Request(URL + path, data=data, method=method,
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req) as r:
        return r.status, r.read()


def rss_kb(field):
    with open("/proc/%d/status" % PID) as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    return 0


def via_daemon(request):
    t0 = time.monotonic()
    _, body = http("POST", "/v1/jobs", request)
    job = json.loads(body)
    while job["status"] in ("accepted", "running"):
        _, body = http("GET", "/v1/jobs/%s?wait=30" % job["id"])
        job = json.loads(body)
    http("GET", "/v1/jobs/%s/result" % job["id"])
    return time.monotonic() - t0, job["id"]


def via_cli(request):
    with tempfile.NamedTemporaryFile("w", suffix=".json") as f:
        json.dump(request, f)
        f.flush()
        t0 = time.monotonic()
        subprocess.run([BUILD + "/rotor", "run", f.name, "-o", "/dev/null"], check=True)
        return time.monotonic() - t0


def wrk(path):
    out = subprocess.run(["wrk", "-t2", "-c64", "-d%ds" % SECONDS, "--latency", URL + path],
                         capture_output=True, text=True, check=True).stdout
    rps = float(re.search(r"Requests/sec:\s+([\d.]+)", out).group(1))
    m = re.search(r"99%\s+([\d.]+)(us|ms|s)", out)
    p99 = float(m.group(1)) * {"us": 1e-3, "ms": 1, "s": 1e3}[m.group(2)]
    errors = re.search(r"Non-2xx or 3xx responses: (\d+)", out)
    return rps, p99, int(errors.group(1)) if errors else 0


def main():
    idle_rss = rss_kb("VmRSS")
    cli, daemon, job_id = [], [], None
    for i in range(3):
        # a different max_points per repetition: a new request hash, the same work
        req = dict(CASE, output={"max_points": 4000 + i})
        cli.append(via_cli(req))
        t, job_id = via_daemon(req)
        daemon.append(t)
    c, d = min(cli), min(daemon)
    over_ms, over_pct = 1e3 * (d - c), 100 * (d - c) / c
    print("figure 3: paper response case: rotor run %.3f s, POST -> successful -> result %.3f s, "
          "overhead %.1f ms (%.1f%%)" % (c, d, over_ms, over_pct))
    rps_idle, p99_idle, err_idle = wrk("/v1/jobs/" + job_id)
    print("figure 3: GET /v1/jobs/{id}, idle workers: %.0f req/s, p99 %.2f ms, non-2xx %d"
          % (rps_idle, p99_idle, err_idle))
    with open("examples/bifurcation-pitch.json") as f:
        sweep = json.load(f)
    sweep["output"] = {"max_points": 4001 + int(time.time()) % 1000}
    _, body = http("POST", "/v1/jobs", sweep)
    sweep_id = json.loads(body)["id"]
    time.sleep(1)
    rps_busy, p99_busy, err_busy = wrk("/v1/jobs/" + job_id)
    busy_rss = rss_kb("VmHWM")
    http("DELETE", "/v1/jobs/" + sweep_id)
    print("figure 3: GET /v1/jobs/{id}, both workers on a sweep: %.0f req/s, p99 %.2f ms, non-2xx %d"
          % (rps_busy, p99_busy, err_busy))
    print("figure 4b: rotord RSS idle %d kB, peak during the sweep %d kB" % (idle_rss, busy_rss))
    print(json.dumps({"bench": "daemon", "rotor_run_s": c, "daemon_s": d, "overhead_ms": over_ms,
                      "overhead_pct": over_pct, "idle_rps": rps_idle, "idle_p99_ms": p99_idle,
                      "busy_rps": rps_busy, "busy_p99_ms": p99_busy, "rss_idle_kb": idle_rss,
                      "rss_busy_peak_kb": busy_rss}))


if __name__ == "__main__":
    main()
