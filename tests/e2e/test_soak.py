"""Crash safety soak: SIGKILL rotord at random moments while jobs stream in.

A submitter thread POSTs small, distinct requests (real engine,
build/rotord; responses and, every 5th, a 3-point sweep), each with its own
Idempotency-Key; a POST whose answer is
lost to a kill is retried with the same key after the restart, so every
submission ends with exactly one job.  The main thread kills the daemon
with SIGKILL SOAK_KILLS times (default 5; `make soak` uses 50) at random
moments (SOAK_SEED picks them; printed; every third kill lands during a
SIGTERM drain) and restarts it on the same data directory.  At the end:

  - every job that got 202 is successful, and its result equals
    `build/rotor run` of its request (stats.wall_s removed);
  - the store holds exactly the jobs that were answered (no duplicate, no
    phantom), results/ holds exactly one file per job and no temporaries;
  - PRAGMA integrity_check on rotord.db is "ok" (python's sqlite3).

A second, deterministic case (bug R2, fixed):
a job whose model removes a preset disk is recovered after a SIGKILL and
must still give the same result as `rotor run`.

Stdlib only; prints "N passed, N failed" last.
"""
import json
import os
import random
import signal
import sqlite3
import subprocess
import sys
import tempfile
import threading
import time
import uuid

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import BUILD, Daemon, check, run  # noqa: E402

ROTORD = os.path.join(BUILD, "rotord")
ROTOR = os.path.join(BUILD, "rotor")
KILLS = int(os.environ.get("SOAK_KILLS", "5"))
SEED = int(os.environ.get("SOAK_SEED", str(random.randrange(1 << 30))))
TOKEN = "soak-" + uuid.uuid4().hex
SOLVER = {"transient_revs": 40, "record_revs": 8, "steps_per_rev": 32}


def job_request(i):
    """The i-th request: distinct (speed), small, a mix of loads and rub;
    every 5th a 3-point sweep (several tasks, run on both workers)."""
    if i % 5 == 4:
        return {"analysis": "bifurcation", "sweep": {"param": "speed", "values": [
            900 + 3.25 * i, 1500 + 3.25 * i, 2100 + 3.25 * i]}, "rub": {"disk1": True},
            "solver": SOLVER}
    return {"analysis": "response", "speed": 800 + 3.25 * i, "attitude": ("none", "pitch",
            "yaw", "roll")[i % 4], "G": (i % 7) * 0.5, "rub": {"disk1": i % 2 == 0,
            "disk2": i % 3 == 0}, "solver": SOLVER}


def without_wall(doc):
    doc = json.loads(json.dumps(doc))
    doc.get("stats", {}).pop("wall_s", None)
    return doc


def rotor_run(req):
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(req, f)
    try:
        p = subprocess.run([ROTOR, "run", f.name, "--threads", "1"], capture_output=True,
                           timeout=120)
    finally:
        os.unlink(f.name)
    check(p.returncode == 0, "rotor run failed: %s" % p.stderr[:300])
    return json.loads(p.stdout)


class Submitter(threading.Thread):
    """POSTs job after job; a POST that gets no answer is retried with its
    key until answered."""

    def __init__(self, daemon, rate_s=0.01):
        super().__init__(daemon=True)
        self.d = daemon
        self.rate_s = rate_s
        self.stop = threading.Event()
        self.jobs = []          # [(key, request, id, status code)]
        self.retries = 0
        self.errors = []
        self.lock = threading.Lock()

    def post(self, key, req):
        while True:
            try:
                s, h, doc = self.d.json("POST", "/v1/jobs", req, {"Idempotency-Key": key},
                                        timeout=5)
            except (OSError, ValueError, AttributeError, TypeError):
                s = None
            if s in (200, 202):
                return s, doc["id"]
            if s is not None and s not in (429, 503):
                self.errors.append("POST answered %s: %s" % (s, doc))
                return s, None
            self.retries += 1
            time.sleep(0.05)   # daemon down or restarting: same key again

    def run(self):
        i = 0
        while not self.stop.is_set():
            key = uuid.uuid4().hex
            req = job_request(i)
            s, job_id = self.post(key, req)
            with self.lock:
                self.jobs.append((key, req, job_id, s))
            i += 1
            time.sleep(self.rate_s)


def wait_all_done(d, ids, timeout):
    end = time.time() + timeout
    pending = set(ids)
    while pending and time.time() < end:
        for i in list(pending):
            s, h, doc = d.json("GET", "/v1/jobs/" + i)
            check(s == 200, "GET %s: %s %s" % (i, s, doc))
            if doc["status"] not in ("accepted", "running"):
                pending.discard(i)
        if pending:
            time.sleep(0.2)
    return pending


def recovered_count(d):
    """The N of the "recovered N unfinished job(s)" line of this start."""
    n = 0
    for line in d.lines:
        if "recovered " in line and " unfinished job" in line:
            n += int(line.split("recovered ")[1].split()[0])
    return n


def list_all(d):
    ids, after = [], None
    while True:
        path = "/v1/jobs?limit=100" + ("&after=" + after if after else "")
        s, h, doc = d.json("GET", path)
        check(s == 200, (s, doc))
        ids += [j["id"] for j in doc["jobs"]]
        after = doc.get("next")
        if not after:
            return ids


def test_sigkill_soak_loses_no_accepted_job():
    rng = random.Random(SEED)
    print("soak: %d kills, SOAK_SEED=%d" % (KILLS, SEED))
    d = Daemon(ROTORD, args=["--workers", "2"], token=TOKEN).start()
    recovered = 0
    try:
        sub = Submitter(d)
        sub.start()
        t0 = time.time()
        for k in range(KILLS):
            time.sleep(rng.uniform(0.05, 0.6))
            if k % 3 == 2:   # some kills land in the middle of a SIGTERM drain
                d.proc.send_signal(signal.SIGTERM)
                time.sleep(rng.uniform(0, 0.3))
            d.proc.send_signal(signal.SIGKILL)
            d.proc.wait()
            d.start()
            recovered += recovered_count(d)
        time.sleep(0.3)
        sub.stop.set()
        sub.join(60)
        check(not sub.is_alive(), "the submitter is stuck")
        kill_phase = time.time() - t0
        check(not sub.errors, sub.errors[:3])
        accepted = [j for j in sub.jobs if j[3] == 202]
        cached = [j for j in sub.jobs if j[3] == 200]
        ids = [j[2] for j in sub.jobs]
        check(len(set(ids)) == len(ids), "two submissions share a job id")
        pending = wait_all_done(d, ids, timeout=120)
        check(not pending, "%d jobs never finished: %s" % (len(pending), sorted(pending)[:3]))
        # the store holds exactly the answered jobs
        stored = list_all(d)
        check(len(stored) == len(set(stored)), "the listing repeats a job")
        check(set(stored) == set(ids), "store and answers differ: %d stored, %d answered; "
              "extra %s, missing %s" % (len(stored), len(ids), sorted(set(stored) - set(ids))[:3],
                                        sorted(set(ids) - set(stored))[:3]))
        # every accepted job: successful, result equal to rotor run
        completed = 0
        for key, req, job_id, s in sub.jobs:
            st, h, doc = d.json("GET", "/v1/jobs/" + job_id)
            check(doc["status"] == "successful", (job_id, doc))
            st, h, res = d.json("GET", "/v1/jobs/%s/result" % job_id)
            check(st == 200, (job_id, st))
            check(without_wall(res) == without_wall(rotor_run(req)),
                  "job %s: result differs from rotor run of %s" % (job_id, json.dumps(req)))
            completed += 1
        d.stop()
        check(d.proc.returncode == 0, "rotord exited %s after SIGTERM" % d.proc.returncode)
        # exactly one result file per job, no temporaries
        rdir = os.path.join(d.data, "results")
        files = sorted(os.listdir(rdir))
        check(files == sorted(i + ".json" for i in ids),
              "results/ holds %d files for %d jobs: %s" % (len(files), len(ids),
                                                           [f for f in files if not
                                                            f.endswith(".json")][:5]))
        db = sqlite3.connect(os.path.join(d.data, "rotord.db"))
        try:
            ic = db.execute("PRAGMA integrity_check").fetchall()
            n = db.execute("SELECT count(*) FROM jobs").fetchone()[0]
        finally:
            db.close()
        check(ic == [("ok",)], "integrity_check: %s" % ic)
        check(n == len(ids), "the jobs table holds %d rows for %d jobs" % (n, len(ids)))
        print("soak: %d kills in %.1f s; %d submissions (%d answered 202, %d cached 200), "
              "%d POST retries after kills, %d completed equal to rotor run, "
              "%d unfinished jobs recovered over the restarts; integrity_check ok" % (
                  KILLS, kill_phase, len(sub.jobs), len(accepted), len(cached), sub.retries,
                  completed, recovered))
    finally:
        d.close()


def test_recovered_job_with_a_removed_disk_equals_rotor_run():
    """Recovery re-validates the stored canonical request: a preset disk that
    the request removed must stay removed (R2, fixed: the normalised model
    writes it as null)."""
    req = {"analysis": "response", "speed": 1500, "model": {"disks": {"disk2": None}},
           "solver": {"transient_revs": 200, "record_revs": 16, "steps_per_rev": 64}}
    d = Daemon(ROTORD, args=["--workers", "1"], token=TOKEN).start()
    try:
        blocker = d.submit({"analysis": "response", "speed": 1234.5,
                            "solver": {"transient_revs": 2000, "record_revs": 8,
                                       "steps_per_rev": 64}})
        doc = d.submit(req)
        d.proc.send_signal(signal.SIGKILL)   # the job is accepted, not run
        d.proc.wait()
        d.start()
        d.json("DELETE", "/v1/jobs/" + blocker["id"])
        done = d.wait_status(doc["id"], timeout=60)
        check(done["status"] == "successful", done)
        s, h, res = d.json("GET", "/v1/jobs/%s/result" % doc["id"])
        want = rotor_run(req)
        check(res["request"]["model"]["disks"].get("disk2") is None
              and "disk2" not in res["request"]["rub"],
              "the recovered job runs with disk2 back in its model")
        check(without_wall(res) == without_wall(want), "recovered result differs from rotor run")
    finally:
        d.close()


TESTS = [test_sigkill_soak_loses_no_accepted_job,
         test_recovered_job_with_a_removed_disk_equals_rotor_run]


def main():
    for p in (ROTORD, ROTOR):
        if not os.access(p, os.X_OK):
            return run(TESTS, "%s not built" % p)
    return run([t for t in TESTS if not sys.argv[1:] or t.__name__ in sys.argv[1:]])


if __name__ == "__main__":
    sys.exit(main())
