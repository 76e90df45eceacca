"""Overload: a flood of POSTs past the queue bound (real build/rotord with
--queue-max 4, 1 worker).

  - every answer is 202, 429 or 503; 429/503 carry Retry-After and a
    problem document; no other 5xx, no dropped connection;
  - at no time are more jobs active than the bound;
  - 64 clients sending 1 MiB bodies at once (128 POSTs) are answered the same way;
  - rotord's peak RSS (VmHWM from /proc/PID/status) stays under
    OVERLOAD_RSS_MB (default 400 MB; x3 for build-asan, x8 for
    build-tsan), and /healthz answers throughout;
  - during the SIGTERM drain POSTs get 503 + Retry-After.

Stdlib only; prints "N passed, N failed" last.
"""
import collections
import concurrent.futures
import http.client
import json
import os
import signal
import sys
import threading
import time
import uuid

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import BUILD, Daemon, check, run_with_daemon  # noqa: E402

ROTORD = os.path.join(BUILD, "rotord")
TOKEN = "overload-" + uuid.uuid4().hex
QUEUE_MAX = 4
# sanitizer builds carry shadow memory: a wider bound there
RSS_MB = int(os.environ.get("OVERLOAD_RSS_MB", str(
    400 * (8 if "tsan" in BUILD else 3 if "asan" in BUILD else 1))))
D = None
# a job of roughly a quarter of a second, so the queue stays full
SOLVER = {"transient_revs": 400, "record_revs": 8, "steps_per_rev": 64}
_n = [0]
_n_lock = threading.Lock()


def body(pad=0):
    with _n_lock:
        _n[0] += 1
        i = _n[0]
    doc = json.dumps({"analysis": "response", "speed": 1000 + i * 0.001, "solver": SOLVER})
    return (doc[:-1] + " " * pad + "}").encode()


def vm(pid, field):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1]) // 1024   # MB
    return -1


def post(data):
    conn = http.client.HTTPConnection("127.0.0.1", D.port, timeout=60)
    try:
        conn.request("POST", "/v1/jobs", body=data, headers={
            "Content-Type": "application/json", "Authorization": "Bearer " + TOKEN})
        r = conn.getresponse()
        b = r.read()
        return r.status, r.getheader("Retry-After"), r.getheader("Content-Type"), b
    except OSError as e:
        return "error: %s" % e, None, None, b""
    finally:
        conn.close()


def check_answers(answers, what):
    codes = collections.Counter(a[0] for a in answers)
    for s, retry, ctype, b in answers:
        check(s in (202, 429, 503), "%s: answer %s %r" % (what, s, b[:200]))
        if s in (429, 503):
            check(retry is not None and retry.isdigit() and int(retry) > 0,
                  "%s: %d without Retry-After" % (what, s))
            check(ctype == "application/problem+json" and json.loads(b)["status"] == s,
                  "%s: %d without a problem document" % (what, s))
    return codes


def active_jobs():
    s, h, m = D.http("GET", "/metrics")
    n = 0
    for line in m.decode().splitlines():
        if line.startswith("rotord_jobs{") and ('"accepted"' in line or '"running"' in line):
            n += int(float(line.split()[-1]))
    return n


def flood(n, workers, pad=0):
    stop = threading.Event()
    peak = [0]
    health = collections.Counter()

    def watch():
        while not stop.is_set():
            try:
                peak[0] = max(peak[0], active_jobs())
                health[D.http("GET", "/healthz", timeout=10)[0]] += 1
            except OSError as e:
                health["error %s" % e] += 1
            time.sleep(0.05)

    w = threading.Thread(target=watch, daemon=True)
    w.start()
    t0 = time.time()
    with concurrent.futures.ThreadPoolExecutor(workers) as ex:
        answers = list(ex.map(lambda _: post(body(pad)), range(n)))
    took = time.time() - t0
    stop.set()
    w.join()
    return answers, took, peak[0], health


def dismiss_all():
    s, h, doc = D.json("GET", "/v1/jobs?limit=1000")
    for j in doc["jobs"]:
        if j["status"] in ("accepted", "running"):
            D.json("DELETE", "/v1/jobs/" + j["id"])


def test_post_flood_gets_429_with_retry_after():
    answers, took, peak, health = flood(600, 32)
    codes = check_answers(answers, "flood")
    check(codes[429] > 0, "no 429 although the queue bound is %d: %s" % (QUEUE_MAX, codes))
    check(peak <= QUEUE_MAX, "%d jobs active, bound %d" % (peak, QUEUE_MAX))
    check(set(health) == {200}, "/healthz during the flood: %s" % dict(health))
    print("overload: 600 POSTs from 32 clients in %.1f s: %s; peak active jobs %d (bound %d); "
          "/healthz %s" % (took, dict(codes), peak, QUEUE_MAX, dict(health)))
    dismiss_all()


def test_one_mib_bodies_from_64_clients_keep_rss_bounded():
    pad = 1024 * 1024 - len(body()) - 8
    answers, took, peak, health = flood(128, 64, pad)
    codes = check_answers(answers, "1 MiB bodies")
    hwm = vm(D.proc.pid, "VmHWM")
    rss = vm(D.proc.pid, "VmRSS")
    print("overload: 128 POSTs of 1 MiB from 64 clients in %.1f s: %s; rotord VmHWM %d MB, "
          "VmRSS now %d MB (bound %d MB)" % (took, dict(codes), hwm, rss, RSS_MB))
    check(set(health) == {200}, "/healthz during the flood: %s" % dict(health))
    check(0 < hwm < RSS_MB, "rotord's peak RSS %d MB is over %d MB" % (hwm, RSS_MB))
    dismiss_all()


def test_drain_answers_503_with_retry_after():
    d = Daemon(ROTORD, args=["--workers", "1", "--queue-max", "2", "--drain-timeout", "2"],
               token=TOKEN).start()
    try:
        slow = dict(SOLVER, transient_revs=20000)
        s, h, doc = d.json("POST", "/v1/jobs", {"analysis": "response", "solver": slow})
        check(s == 202, (s, doc))
        d.wait_status(doc["id"], ("running",))
        d.signal(signal.SIGTERM)
        # the signal is handled asynchronously (and later still under TSan):
        # wait until the daemon logged that it drains
        check(d.wait_for_log("draining", timeout=10),
              "SIGTERM not handled within 10 s (docs/reliability.md R7 under TSan)")
        seen = collections.Counter()
        t0 = time.time()
        while time.time() - t0 < 5 and d.proc.poll() is None:
            try:
                s, h, b = d.http("POST", "/v1/jobs", {"analysis": "response",
                                                      "speed": 1 + time.time() % 1000},
                                 timeout=5)
            except OSError:
                break   # the listener is closed
            seen[s] += 1
            if s == 503:
                check(h.get("retry-after", "").isdigit(), h)
                check(h["content-type"] == "application/problem+json", h)
            else:
                check(False, "POST while draining answered %s %r" % (s, b[:200]))
            time.sleep(0.05)
        check(d.wait_exit(15) == 0, "rotord did not exit 0 after the drain")
        print("overload: POSTs during the drain: %s" % dict(seen))
    finally:
        d.close()


def cpu_seconds(pid):
    f = open("/proc/%d/stat" % pid).read().rsplit(")", 1)[1].split()
    return (int(f[11]) + int(f[12])) / os.sysconf("SC_CLK_TCK")


def test_out_of_descriptors_pauses_and_recovers():
    """With its descriptors used up, rotord neither spins on the readable
    listening socket (server/gate.c pauses accept) nor stops serving once
    they are free again."""
    import resource
    import socket
    d = Daemon(ROTORD, args=["--workers", "1"], token=TOKEN).start()
    held = []
    try:
        nfd = len(os.listdir("/proc/%d/fd" % d.proc.pid))
        resource.prlimit(d.proc.pid, resource.RLIMIT_NOFILE, (nfd + 24, nfd + 24))
        one = b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n"
        for _ in range(40):   # kept alive: each holds one or two of rotord's descriptors
            c = socket.create_connection(("127.0.0.1", d.port), timeout=5)
            c.sendall(one)
            held.append(c)
        time.sleep(1)
        cpu0 = cpu_seconds(d.proc.pid)
        time.sleep(2)
        used = cpu_seconds(d.proc.pid) - cpu0
        check(used < 0.5, "rotord used %.2f s of CPU in 2 s while out of descriptors" % used)
        check(any("pausing" in line for line in d.lines), "no accept pause was logged")
        for c in held:
            c.close()
        held = []
        t0 = time.time()
        s = None
        while time.time() - t0 < 10:
            try:
                s, h, b = d.http("GET", "/healthz", timeout=2)
                if s == 200:
                    break
            except OSError:
                pass
            time.sleep(0.2)
        check(s == 200, "/healthz answered %s after the descriptors were freed" % s)
        print("overload: out of descriptors: %.2f s CPU in 2 s, then served" % used)
    finally:
        for c in held:
            c.close()
        d.close()


TESTS = [test_post_flood_gets_429_with_retry_after,
         test_one_mib_bodies_from_64_clients_keep_rss_bounded,
         test_drain_answers_503_with_retry_after,
         test_out_of_descriptors_pauses_and_recovers]


def main():
    global D
    D = Daemon(ROTORD, args=["--workers", "1", "--queue-max", str(QUEUE_MAX)], token=TOKEN)
    return run_with_daemon(TESTS, D)


if __name__ == "__main__":
    sys.exit(main())
