"""build/rotor-sweep under mpirun: the result document equals `rotor run` of
the same request byte for byte, except stats.wall_s, with 1, 2 and 4 ranks
(4 oversubscribe this 2-core machine).  Skips cleanly when mpirun or
rotor-sweep is absent.  Stdlib only; prints "N passed, N failed" last."""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import traceback

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import BUILD, mpi_sanitizer_env, write_mpi_leak_suppressions  # noqa: E402

ROTOR = os.path.join(BUILD, "rotor")
SWEEP = os.path.join(BUILD, "rotor-sweep")
MPIRUN = shutil.which("mpirun")
SMALL = {"transient_revs": 20, "record_revs": 16, "steps_per_rev": 64}
PAPER = {"attitude": "pitch", "G": 2, "rub": {"disk1": True, "disk2": True}}
CASES = {
    "bifurcation": dict(PAPER, analysis="bifurcation", solver=SMALL,
                        sweep={"param": "speed", "from": 500, "to": 2700, "step": 200}),
    "waterfall": dict(PAPER, analysis="waterfall", speed=2400, solver=SMALL,
                      sweep={"param": "G", "from": 0, "to": 5, "step": 0.5}),
    "campbell": {"analysis": "campbell", "sweep": {"param": "speed", "from": 0, "to": 3000,
                                                    "step": 100}},
    # about the operating point: rotor run keeps each speed's for the
    # result, the ranks' results do not carry it (solved again on rank 0)
    "campbell_loaded": {"analysis": "campbell", "attitude": "pitch", "G": 5,
                        "linearisation": "loaded",
                        "sweep": {"param": "speed", "from": 0, "to": 3000, "step": 250}},
    "regime_map": dict(PAPER, analysis="regime_map", solver=SMALL,
                       sweep={"x": {"param": "speed", "from": 500, "to": 2500, "step": 500},
                              "y": {"param": "G", "values": [0, 3, 6]}}),
    # the auto steady-state protocol: per-point transient and record lengths
    # travel with the task results (api/task_io.c)
    "bifurcation_auto": dict(PAPER, analysis="bifurcation",
                             solver=dict(SMALL, transient="auto", transient_revs=60),
                             sweep={"param": "speed", "from": 500, "to": 2700, "step": 200}),
}
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_btl_vader_single_copy_mechanism="none",
           OMPI_MCA_rmaps_base_oversubscribe="1")
TMP = tempfile.mkdtemp(prefix="rotor-mpi-test-")
# Sanitizer builds (make asan): Open MPI's own leaks are suppressed, ours
# still fail (harness.mpi_sanitizer_env).  No effect on normal builds.
SUPP = os.path.join(TMP, "lsan-mpi.supp")
write_mpi_leak_suppressions(SUPP)
ENV.update(mpi_sanitizer_env(SUPP))
WALL = re.compile(r'"wall_s":[^,}]*')


class Failed(Exception):
    pass


def check(cond, what=""):
    if not cond:
        raise Failed(str(what)[:2000])


def write_req(name, req):
    path = os.path.join(TMP, name + ".json")
    with open(path, "w") as f:
        json.dump(req, f)
    return path


def rotor_run(req_path):
    out = req_path + ".rotor.out"
    p = subprocess.run([ROTOR, "run", req_path, "-o", out], capture_output=True, timeout=120)
    check(p.returncode == 0, p.stderr)
    with open(out) as f:
        return f.read()


def mpi(n, *args, timeout=120):
    cmd = [MPIRUN, "-np", str(n), "--oversubscribe", "--bind-to", "none",
           "--mca", "btl", "self,vader", SWEEP] + list(args)
    return subprocess.run(cmd, capture_output=True, timeout=timeout, env=ENV)


def sweep_run(n, req_path, *extra):
    out = "%s.mpi%d.out" % (req_path, n)
    p = mpi(n, req_path, "-o", out, *extra)
    check(p.returncode == 0, (n, p.returncode, p.stderr))
    with open(out) as f:
        return f.read(), p.stderr.decode("utf-8", "replace")


def without_wall(text):
    """The document text with its stats.wall_s member removed (and a valid
    document: the canonical JSON text equals the raw text)."""
    doc = json.loads(text)
    check("wall_s" in doc["stats"], "no stats.wall_s")
    return WALL.sub("", text.strip())


def equal_for_ranks(name, ranks=(1, 2, 4)):
    path = write_req(name, CASES[name])
    ref = without_wall(rotor_run(path))
    for n in ranks:
        t0 = time.time()
        got, err = sweep_run(n, path, "-v")
        check(without_wall(got) == ref, "%s with %d ranks differs from rotor run" % (name, n))
        print("%s: -np %d equals rotor run byte for byte except stats.wall_s (%.2f s): %s"
              % (name, n, time.time() - t0, err.strip().splitlines()[-1]))


def test_bifurcation_equals_rotor_run():
    equal_for_ranks("bifurcation")


def test_waterfall_equals_rotor_run():
    equal_for_ranks("waterfall")


def test_campbell_equals_rotor_run():
    equal_for_ranks("campbell")


def test_loaded_campbell_equals_rotor_run():
    equal_for_ranks("campbell_loaded", ranks=(2,))


def test_regime_map_equals_rotor_run():
    equal_for_ranks("regime_map")


def test_auto_protocol_equals_rotor_run():
    equal_for_ranks("bifurcation_auto", ranks=(2,))


def test_points_are_dealt_to_every_rank():
    path = write_req("bifurcation", CASES["bifurcation"])
    _, err = sweep_run(2, path, "-v")
    line = [l for l in err.splitlines() if "tasks per rank:" in l][-1]
    counts = [int(x) for x in line.split("tasks per rank:")[1].split()]
    check(len(counts) == 2 and sum(counts) == 12 and min(counts) >= 1, line)


def test_failed_points_are_data():
    req = dict(PAPER, analysis="bifurcation", G=5,
               solver={"max_iter": 1, "tol": 1e-14, "transient_revs": 20, "record_revs": 16,
                       "steps_per_rev": 16},
               sweep={"param": "speed", "values": [1000, 1500, 2000, 2500]})
    path = write_req("failing", req)
    ref = rotor_run(path)
    check(len(json.loads(ref)["bifurcation"]["failures"]) == 4, "expected failing points")
    got, _ = sweep_run(2, path)
    check(without_wall(got) == without_wall(ref), "failures differ from rotor run")


def test_continuation_and_response_run_on_rank_0():
    cont = dict(CASES["bifurcation"],
                sweep={"param": "speed", "from": 1500, "to": 1000, "step": 100,
                       "continuation": True})
    resp = dict(PAPER, analysis="response", speed=2400, solver=SMALL)
    for name, req in (("continuation", cont), ("response", resp)):
        path = write_req(name, req)
        ref = without_wall(rotor_run(path))
        got, err = sweep_run(2, path, "-v")
        check(without_wall(got) == ref, "%s differs from rotor run" % name)
        check("run on rank 0" in err, err)


def test_bad_request_exits_2_with_the_problem():
    path = write_req("bad", {"analysis": "bifurcation", "G": -1})
    p = mpi(2, path)
    check(p.returncode == 2, p.returncode)
    first = p.stderr.decode().splitlines()[0]
    doc = json.loads(first)
    check(doc["status"] == 400 and doc["errors"][0]["pointer"] == "/G", doc)
    p = mpi(2, os.path.join(TMP, "no-such-file.json"))
    check(p.returncode == 2 and b"cannot read" in p.stderr, p.stderr)


def test_a_run_failure_exits_1_with_the_same_problem_as_rotor_run():
    # soft bearings: the sweep's static equilibrium does not converge
    req = {"analysis": "bifurcation",
           "model": {"bearings": {"bearing1": {"Kb": 1e-3}, "bearing2": {"Kb": 1e-3}}},
           "sweep": {"param": "speed", "values": [1000, 2000, 3000]},
           "solver": {"transient_revs": 2, "record_revs": 8, "steps_per_rev": 16}}
    path = write_req("basefail", req)
    p = subprocess.run([ROTOR, "run", path], capture_output=True, timeout=60)
    check(p.returncode == 1, p.returncode)
    ref = p.stderr.decode().splitlines()[0]
    check(json.loads(ref)["status"] == 422, ref)
    for n in (1, 2):
        q = mpi(n, path)
        check(q.returncode == 1, (n, q.returncode, q.stderr))
        check(q.stderr.decode().splitlines()[0] == ref, (n, q.stderr[:400]))


def test_result_to_stdout_and_progress_lines():
    path = write_req("bifurcation", CASES["bifurcation"])
    p = mpi(2, path, "--progress")
    check(p.returncode == 0, p.stderr)
    check(without_wall(p.stdout.decode()) == without_wall(rotor_run(path)), "stdout differs")
    lines = [l for l in p.stderr.decode().splitlines() if l.startswith("progress ")]
    check(lines and lines[-1] == "progress 12 12", lines[-3:])


def main():
    if not MPIRUN or not os.access(SWEEP, os.X_OK):
        print("SKIP: %s" % ("mpirun not found" if not MPIRUN else SWEEP + " not built"))
        print("0 passed, 0 failed")
        return 0
    tests = [(k, v) for k, v in sorted(globals().items()) if k.startswith("test_")]
    passed = failed = 0
    t_all = time.time()
    for name, fn in tests:
        t0 = time.time()
        try:
            fn()
            passed += 1
            print("ok   %s (%.1f s)" % (name, time.time() - t0))
        except Exception:
            failed += 1
            print("FAIL %s" % name)
            traceback.print_exc(file=sys.stdout)
    shutil.rmtree(TMP, ignore_errors=True)
    print("total %.1f s" % (time.time() - t_all))
    print("%d passed, %d failed" % (passed, failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
