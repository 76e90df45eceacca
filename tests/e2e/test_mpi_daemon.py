"""rotord with --mpi-launcher: a sweep of at least --mpi-threshold points
runs as a child `mpirun ... rotor-sweep`; its progress and result flow back
into the job (the result equals `rotor run`'s), a smaller sweep runs in
process, and DELETE kills the child.  Skips cleanly without mpirun,
rotor-sweep or rotord.  Stdlib only; prints "N passed, N failed" last."""
import os
import re
import shutil
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import (BUILD, ROTOR, Daemon, check, mpi_sanitizer_env,  # noqa: E402
                     rotor_run, run, write_mpi_leak_suppressions)

ROTORD = os.path.join(BUILD, "rotord")
SWEEP = os.path.join(BUILD, "rotor-sweep")
MPIRUN = shutil.which("mpirun")
LAUNCHER = "mpirun -np 2 --oversubscribe --bind-to none --mca btl self,vader"
THRESHOLD = 10
SMALL = {"transient_revs": 20, "record_revs": 16, "steps_per_rev": 64}
PAPER = {"attitude": "pitch", "G": 2, "rub": {"disk1": True, "disk2": True}}
BIG = dict(PAPER, analysis="bifurcation", solver=SMALL,
           sweep={"param": "speed", "from": 500, "to": 2700, "step": 200})        # 12 points
BELOW = dict(BIG, sweep={"param": "speed", "from": 500, "to": 1300, "step": 200})  # 5 points
LONG = dict(PAPER, analysis="bifurcation",                                         # ~1 min
            sweep={"param": "speed", "from": 500, "to": 3000, "step": 10})
ENV = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
       "OMPI_MCA_btl_vader_single_copy_mechanism": "none"}
# Sanitizer builds (make asan): the child rotor-sweep inherits the daemon's
# environment; suppress only Open MPI's own leaks (as test_mpi.py does).
SUPP = os.path.join(tempfile.gettempdir(), "rotor-lsan-mpi-%d.supp" % os.getpid())
ENV.update(mpi_sanitizer_env(SUPP))
WALL = re.compile(rb'"wall_s":[^,}]*')
D = None


def mpi_lines():
    return [l for l in D.lines if " mpi: " in l]


def children():
    """rotor-sweep processes started by a daemon (only those pass --tasks-out)."""
    found = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open("/proc/%s/cmdline" % pid, "rb") as f:
                argv = f.read().split(b"\0")
        except OSError:
            continue
        if any(a.endswith(b"rotor-sweep") for a in argv) and b"--tasks-out" in argv:
            found.append(int(pid))
    return found


def test_a_sweep_above_the_threshold_runs_through_the_launcher():
    before = len(mpi_lines())
    doc = D.submit(BIG)
    done = D.wait_status(doc["id"], timeout=60)
    check(done["status"] == "successful" and done["progress"] == 100, done)
    s, h, body = D.http("GET", "/v1/jobs/%s/result" % doc["id"])
    check(s == 200, (s, body[:300]))
    rc, out, err = rotor_run(BIG)
    check(rc == 0, err)
    check(WALL.sub(b"", body.strip()) == WALL.sub(b"", out.strip()),
          "the MPI job's result differs from rotor run")
    lines = mpi_lines()[before:]
    check(len(lines) == 1 and "12 points via" in lines[0], lines)


def test_two_mpi_jobs_at_once():
    a, b = D.submit(dict(BIG, G=1)), D.submit(dict(BIG, G=4))
    for doc in (a, b):
        check(D.wait_status(doc["id"], timeout=90)["status"] == "successful", doc)


def test_a_sweep_below_the_threshold_runs_in_process():
    before = len(mpi_lines())
    doc = D.submit(BELOW)
    done = D.wait_status(doc["id"], timeout=60)
    check(done["status"] == "successful", done)
    check(len(mpi_lines()) == before, mpi_lines()[before:])


def test_progress_flows_back_and_cancel_kills_the_child():
    doc = D.submit(LONG)
    seen, end = 0, time.time() + 30
    while time.time() < end and seen < 2:
        s, h, st = D.json("GET", "/v1/jobs/%s?wait=2" % doc["id"])
        check(st["status"] in ("accepted", "running"), st)
        seen = st["progress"]
    check(0 < seen < 100, "no progress from the child: %s" % seen)
    check(children(), "no rotor-sweep child is running")
    s, h, d = D.json("DELETE", "/v1/jobs/" + doc["id"])
    check(s == 200 and d["status"] == "dismissed", (s, d))
    end = time.time() + 5
    while time.time() < end and children():
        time.sleep(0.1)
    check(not children(), "rotor-sweep still runs 5 s after DELETE: %s" % children())
    # the daemon goes on working
    doc = D.submit(dict(BIG, G=3))
    check(D.wait_status(doc["id"], timeout=60)["status"] == "successful")


def test_the_daemon_exits_cleanly():
    D.stop()
    check(D.proc.returncode == 0, "rotord exited %s:\n%s" % (D.proc.returncode,
                                                             "\n".join(D.lines[-30:])))


def main():
    global D
    missing = [p for p in (ROTORD, ROTOR, SWEEP) if not os.access(p, os.X_OK)]
    if not MPIRUN or missing:
        return run([], "mpirun not found" if not MPIRUN else "not built: " + " ".join(missing))
    write_mpi_leak_suppressions(SUPP)
    D = Daemon(ROTORD, args=["--workers", "2", "--mpi-launcher", LAUNCHER,
                             "--mpi-threshold", str(THRESHOLD)], env=ENV).start()
    try:
        return run([test_a_sweep_above_the_threshold_runs_through_the_launcher,
                    test_two_mpi_jobs_at_once,
                    test_a_sweep_below_the_threshold_runs_in_process,
                    test_progress_flows_back_and_cancel_kills_the_child,
                    test_the_daemon_exits_cleanly])
    finally:
        D.close()
        os.unlink(SUPP)


if __name__ == "__main__":
    sys.exit(main())
