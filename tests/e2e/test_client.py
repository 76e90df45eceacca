"""rotorclient (clients/python) against a real rotord: the Client calls,
the typed exceptions, SSE, the CLI, a batch that survives a daemon restart,
and the plots.  Stdlib only; the plot test runs /usr/bin/python3 when it
has matplotlib and is skipped (reported) otherwise."""
import csv
import glob
import io
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import uuid

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
CLIENT_PATH = os.path.join(ROOT, "clients", "python")
sys.path.insert(0, os.path.join(HERE, "..", "fake"))
sys.path.insert(0, CLIENT_PATH)
from harness import BUILD, Daemon, check, run  # noqa: E402
import rotorclient  # noqa: E402
from rotorclient import batch  # noqa: E402

ROTORD = os.path.join(BUILD, "rotord")
TOKEN = "t0k3n-" + uuid.uuid4().hex
SMALL = {"transient_revs": 20, "record_revs": 16, "steps_per_rev": 64}
PAPER = {"analysis": "response", "speed": 2400, "attitude": "pitch", "G": 5,
         "rub": {"disk1": True, "disk2": True}, "solver": SMALL}
# A sweep that runs for many seconds on 2 workers (cancelled by the tests).
LONG = {"analysis": "bifurcation", "sweep": {"param": "speed", "from": 500, "to": 3000,
                                             "step": 5}}
UNBALANCE = {"analysis": "unbalance_response", "sweep": {"values": [300, 600, 900]},
             "output": {"nodes": ["disk1", "bearing1"]}}
D = None


def client(token=TOKEN):
    return rotorclient.Client("http://127.0.0.1:%d" % D.port, token=token)


def cli(*args, python=sys.executable, env=None, timeout=120):
    e = dict(os.environ, PYTHONPATH=CLIENT_PATH, ROTORD_URL="http://127.0.0.1:%d" % D.port,
             ROTORD_TOKEN=TOKEN)
    e.update(env or {})
    p = subprocess.run([python, "-m", "rotorclient"] + list(args), capture_output=True,
                       text=True, env=e, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def raises(cls, fn):
    try:
        fn()
    except cls as e:
        return e
    raise AssertionError("expected %s" % cls.__name__)


def test_submit_wait_result():
    c = client()
    job = c.submit(PAPER)
    check(len(job["id"]) == 32 and job["status"] in ("accepted", "running", "successful"), job)
    seen = []
    done = c.wait(job["id"], timeout=30, on_update=seen.append)
    check(done["status"] == "successful" and done["progress"] == 100, done)
    check(seen and seen[-1]["status"] == "successful", seen)
    res = c.result(job["id"])
    check(res["schema"] == "rotor-result/1", res.keys())
    check(res["request_hash"] == done["request_hash"])
    check(res["orbit"][0]["node"] == "disk1" and len(res["orbit"][0]["x"]) > 100)
    check(res["spectrum"][0]["order"][-1] > 1)
    again = c.submit(PAPER)
    check(again.get("cached") is True and again["status"] == "successful", again)
    check(c.status(job["id"])["status"] == "successful")
    plain = c.submit(dict(PAPER, G=3))
    check(c.wait(plain["id"], poll=0, timeout=30)["status"] == "successful")
    ids = [j["id"] for j in c.list(limit=50)["jobs"]]
    check(job["id"] in ids, ids)


def test_problem_exceptions():
    c = client()
    e = raises(rotorclient.BadRequest,
               lambda: c.submit({"analysis": "nope", "G": -1, "speedd": 1}))
    check(e.status == 400 and e.problem["type"] == "urn:rotord:invalid-request", e.problem)
    pointers = sorted(x["pointer"] for x in e.errors)
    check(pointers == ["/G", "/analysis", "/speedd"], pointers)
    e = raises(rotorclient.Unauthorized, lambda: client("wrong-token").submit(PAPER))
    check(e.status == 401 and e.problem.get("title") == "Unauthorized", e.problem)
    raises(rotorclient.Unauthorized, lambda: client(None).list())
    e = raises(rotorclient.NotFound, lambda: c.status("0" * 32))
    check(e.status == 404)
    raises(rotorclient.NotFound, lambda: c.result("f" * 32))
    job = c.submit(LONG)
    try:
        e = raises(rotorclient.Conflict, lambda: c.result(job["id"]))
        check(e.status == 409, e.problem)
        t0 = time.monotonic()
        raises(TimeoutError, lambda: c.wait(job["id"], timeout=1.5))
        check(time.monotonic() - t0 < 4, "wait overran its timeout")
    finally:
        gone = c.cancel(job["id"])
    check(gone["status"] == "dismissed", gone)
    dead = rotorclient.Client("http://127.0.0.1:1", token=TOKEN)
    e = raises(rotorclient.ConnectionFailed, dead.list)
    check(isinstance(e, ConnectionError) and e.status == 0)


def test_queue_full():
    """A daemon with room for one job: the second is QueueFull with the
    daemon's Retry-After."""
    d = Daemon(ROTORD, token=TOKEN, args=["--workers", "1", "--queue-max", "1"]).start()
    try:
        c = rotorclient.Client("http://127.0.0.1:%d" % d.port, token=TOKEN)
        first = c.submit(LONG)
        e = raises(rotorclient.QueueFull, lambda: c.submit(dict(LONG, G=1)))
        check(e.status in (429, 503) and e.retry_after >= 1, (e.status, e.retry_after))
        c.cancel(first["id"])
    finally:
        d.close()


def test_events_validate_preset():
    c = client()
    req = dict(PAPER, G=2.5)
    job = c.submit(req)
    events = list(c.events(job["id"]))
    check(events and events[-1].event == "end", events)
    check(events[-1].data["status"] == "successful", events[-1])
    check(all(ev.data["id"] == job["id"] for ev in events))
    norm = c.validate({"analysis": "response"})
    check(norm["solver"]["steps_per_rev"] == 256 and norm["attitude"] == "none", norm)
    raises(rotorclient.BadRequest, lambda: c.validate({"analysis": "response", "G": 99}))
    preset = c.preset()
    check(sorted(preset["disks"]) == ["disk1", "disk2"], preset.keys())


def test_cli_commands():
    path = os.path.join(D.tmp.name, "req.json")
    with open(path, "w") as f:
        json.dump(dict(PAPER, G=7.5), f)
    rc, out, err = cli("submit", path)
    check(rc == 0, err)
    job_id = json.loads(out)["id"]
    rc, out, err = cli("wait", job_id)
    check(rc == 0 and json.loads(out)["status"] == "successful", (rc, out, err))
    res_path = os.path.join(D.tmp.name, "res.json")
    rc, out, err = cli("result", job_id, "-o", res_path)
    check(rc == 0 and json.load(open(res_path))["orbit"], err)
    rc, out, err = cli("status", job_id)
    check(rc == 0 and json.loads(out)["progress"] == 100, err)
    rc, out, err = cli("submit", "-", env={"ROTORD_TOKEN": TOKEN})
    check(rc == 1, (rc, err))   # empty stdin is not JSON
    bad = os.path.join(D.tmp.name, "bad.json")
    with open(bad, "w") as f:
        json.dump({"analysis": "response", "G": -1}, f)
    rc, out, err = cli("submit", bad)
    check(rc == 2 and "/G" in err, (rc, err))
    # an unbalance response: its table is the CSV's default, the stdlib table equals it
    job = client().submit(UNBALANCE)
    client().wait(job["id"], timeout=30)
    rc, out, err = cli("result", job["id"][:8], "--csv")
    rows = list(csv.reader(io.StringIO(out)))
    check(rc == 0 and rows[0] == ["line", "ratio", "node", "speed [rad/s]", "x_amp [m]",
                                  "x_phase [rad]", "y_amp [m]", "y_phase [rad]", "major [m]",
                                  "minor [m]", "whirl_index"] and len(rows) == 7, (rc, out, err))
    table = client().result(job["id"]).table()
    check(list(table) == rows[0] and list(table["line"]) == [r[0] for r in rows[1:]] and
          list(table["node"]) == [r[2] for r in rows[1:]] == ["disk1"] * 3 + ["bearing1"] * 3,
          table)
    for k, col in enumerate(rows[0]):
        if col not in ("line", "node"):   # numbers: the same doubles as the CSV's
            check([float(v) for v in table[col]] == [float(r[k]) for r in rows[1:]], col)
    rc, out, err = cli("list", "--analysis", "unbalance_response")
    check(rc == 0 and [j["analysis"] for j in json.loads(out)["jobs"]] == ["unbalance_response"],
          (rc, out, err))
    rc, out, err = cli("list", env={"ROTORD_TOKEN": "nope"})
    check(rc == 1 and "401" in err, (rc, err))


def test_map_failures_are_named():
    """A regime map's failed cell is a failure of the result (it once was
    not: Result.failures read line sweeps only), counted among the map's
    cells (in the batch summary too) and named by both its parameter
    values (the plot command's report)."""
    req = {"analysis": "regime_map", "attitude": "pitch", "G": 2,
           "rub": {"disk1": True, "disk2": True},
           "sweep": {"x": {"param": "speed", "values": [2400]},
                     "y": {"param": "rub.mu", "values": [0.02, 0.3]}},
           "solver": {"transient_revs": 50, "record_revs": 16, "steps_per_rev": 64}}
    job = client().submit(req)
    r = client().wait(job["id"], timeout=60)
    check(r["status"] == "successful", r)
    res = client().result(job["id"])
    check(res.point_count == 2 and [f["y"] for f in res.failures] == [0.3], res.failures)
    text = rotorclient.result.failure_text(res.failures[0], *res.map_params)
    check(text.startswith("speed = 2400 rad/s, rub.mu = 0.3: diverged"), text)
    # the batch summary counts the map's cells
    row = batch.summarise(res)
    check(row.get("failed_points") == "1 of 2", row)


def test_batch_summary_of_linear_analyses():
    """A Campbell diagram's row has its critical speeds and their log
    decrements, and the lowest onset of an instability; a critical speed map's the speeds where its modes meet the
    bearings, low-high; a frequency response's the first node's receptance
    peaks with their Q factors."""
    job = client().submit({"analysis": "campbell"})
    client().wait(job["id"], timeout=60)
    res = client().result(job["id"])
    row = batch.summarise(res)
    fw = sorted((x for x in res["campbell"]["crossings"] if x["whirl"] == "forward"),
                key=lambda x: x["speed"])
    check(row["critical_speeds [rad/s]"].split() == ["%.1f" % x["speed"] for x in fw] and
          row["critical_log_decs"].split() == ["%.3f" % x["log_dec"] for x in fw], row)
    check(row["instability_onset [rad/s]"] == "", row)   # the paper rotor is stable
    # on cross-coupled bearings rising with speed: the onset of its instability
    brg = {"type": "linear", "Nb": None, "Kb": None, "delta0": None, "r_i": None, "R_o": None,
           "ring": None, "speeds": [0, 3000], "kxx": 2e7, "kyy": 2e7, "kxy": [0, 4e6],
           "kyx": [0, -4e6], "cxx": 2000, "cyy": 2000}
    job = client().submit({"analysis": "campbell", "sweep": {"from": 0, "to": 3000, "step": 100},
                           "model": {"bearings": {"bearing1": brg, "bearing2": brg}}})
    client().wait(job["id"], timeout=60)
    res = client().result(job["id"])
    onsets = [t["speed"] for t in res["campbell"]["stability_thresholds"] if t["onset"]]
    check(onsets and batch.summarise(res)["instability_onset [rad/s]"] == "%.1f" % min(onsets),
          (onsets, batch.summarise(res)))
    job = client().submit({"analysis": "critical_speed_map", "sweep": {"points": 11}})
    client().wait(job["id"], timeout=60)
    res = client().result(job["id"])
    row = batch.summarise(res)
    m0 = [x["speed"] for x in res["critical_speed_map"]["intersections"] if x["mode"] == 0]
    check(row["bearing_critical_speeds [rad/s]"].split()[0] ==
          "%.1f-%.1f" % (min(m0), max(m0)) and row["failed_points"] == "0 of 11", row)
    # an unbalance response's with an operating range: the first node's
    # peaks with their separation margins and whether they meet API 617's
    job = client().submit({"analysis": "unbalance_response",
                           "sweep": {"from": 0, "to": 3000, "step": 50},
                           "output": {"operating_speeds": [800, 1500]}})
    client().wait(job["id"], timeout=60)
    res = client().result(job["id"])
    row = batch.summarise(res)
    pk = res["unbalance_response"]["lines"][0]["nodes"][0]["peaks"]
    check(row["separation_margins [%]"].split() == ["%.1f" % p["separation_margin"] for p in pk]
          and row["meets_separation_margins"].split() ==
          [{True: "yes", False: "no"}.get(p["meets_separation_margin"], "-") for p in pk] and
          "yes" in row["meets_separation_margins"], row)
    # a frequency response's: the first node's receptance peaks and their Q
    job = client().submit({"analysis": "frequency_response", "speed": 1500,
                           "sweep": {"from": 100, "to": 3000, "step": 50, "input": "disk1.x"}})
    client().wait(job["id"], timeout=60)
    res = client().result(job["id"])
    row = batch.summarise(res)
    e = res["frequency_response"]["nodes"][0]
    check(row["x_peak_frequencies [rad/s]"].split() == ["%.1f" % p["frequency"]
                                                         for p in e["x_peaks"]] and
          row["x_q_factors"].split()[0] == "%.2f" % e["x_peaks"][0]["amplification_factor"] and
          len(e["x_peaks"]) >= 2 and row["failed_points"] == "0 of 59" and
          row["node"] == e["node"], row)


def test_grid_expansion():
    # rub=on,off asks the daemon for the model's disks (ModelInfo): here the
    # paper preset's
    items = batch.grid({"analysis": "response"},
                       ["attitude=pitch,yaw,roll", "G=2.5,5", "rub=on,off"],
                       batch.ModelInfo(client()))
    check(len(items) == 12, len(items))
    name, req, params = items[0]
    check(req == {"analysis": "response", "attitude": "pitch", "G": 2.5,
                  "rub": {"disk1": True, "disk2": True}}, req)
    check(name == "attitude=pitch_G=2.5_rub=on" and params["rub"] == "on", name)
    check(items[-1][1]["rub"] == {"disk1": False, "disk2": False})
    _, req, _ = batch.grid({"analysis": "response"}, ["solver.steps_per_rev=64"])[0]
    check(req["solver"] == {"steps_per_rev": 64}, req)


def test_batch_jsonl_rerun_and_progress():
    """A JSON Lines batch; run again, it keeps the result files; the
    progress bar on a terminal."""
    work = tempfile.mkdtemp(dir=D.tmp.name)
    jsonl = os.path.join(work, "reqs.jsonl")
    with open(jsonl, "w") as f:
        f.write("# two requests\n%s\n\n%s\n" % (json.dumps(PAPER), json.dumps(dict(PAPER, G=1))))
    out_dir = os.path.join(work, "out")
    for attempt in (1, 2):
        rc, out, err = cli("batch", "--jsonl", jsonl, "-o", out_dir)
        check(rc == 0, err)
        with open(os.path.join(out_dir, "summary.csv")) as f:
            rows = list(csv.DictReader(f))
        check([r["name"] for r in rows] == ["0001", "0002"], rows)
        check(all(r["status"] == "successful" for r in rows), rows)
        if attempt == 2:
            check(all(r["cached"] == "file" for r in rows), rows)
    with open(os.path.join(out_dir, "0002.json")) as f:
        check(json.load(f)["request"]["G"] == 1)

    class Tty(io.StringIO):
        def isatty(self):
            return True
    tty = Tty()
    bar = batch.Progress(2, tty)
    bar.finished("a", "successful")
    bar.finished("b", "failed")
    text = tty.getvalue()
    check(text.startswith("\r[###############...............] 1/2 done, 0 failed"), repr(text))
    check("2/2 done, 1 failed" in text and text.endswith("\n"), repr(text))
    bad = os.path.join(work, "bad.jsonl")
    with open(bad, "w") as f:
        f.write('{"analysis": "response"}\n[1]\n')
    rc, out, err = cli("batch", "--jsonl", bad, "-o", out_dir)
    check(rc == 1 and "bad.jsonl:2" in err, (rc, err))


def test_batch_survives_restart():
    """8 jobs on a daemon with 1 worker.  The batch starts while the daemon
    is down (submissions retry), the daemon comes up, and is stopped and
    started again on the same port after the second result arrives (waits
    resume)."""
    out_dir = os.path.join(D.tmp.name, "batch")
    base = dict(PAPER, solver={"transient_revs": 500, "record_revs": 32, "steps_per_rev": 128})
    e = dict(os.environ, PYTHONPATH=CLIENT_PATH, ROTORD_TOKEN=TOKEN)
    d = Daemon(ROTORD, token=TOKEN, args=["--workers", "1", "--drain-timeout", "0"]).start()
    p = None
    try:
        port = d.port
        d.args += ["--listen", "127.0.0.1:%d" % port]
        d.stop()

        def results():
            return len(glob.glob(os.path.join(out_dir, "*.json")))

        p = subprocess.Popen(
            [sys.executable, "-m", "rotorclient", "--url", "http://127.0.0.1:%d" % port,
             "batch", "--base", json.dumps(base), "-o", out_dir, "-j", "3",
             "--retry-for", "20", "--grid", "attitude=pitch,yaw", "G=2.5,5", "rub=on,off"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=e)
        time.sleep(1.0)   # the batch meets connection refused
        check(p.poll() is None and results() == 0, "the batch did not wait for the daemon")
        d.start()
        end = time.time() + 30
        while results() < 2 and time.time() < end:
            time.sleep(0.05)
        before = results()
        d.signal(signal.SIGTERM)
        d.wait_exit()
        check(before < 8, "the batch ended before the restart (%d results)" % before)
        time.sleep(1.0)
        d.start()
        out, err = p.communicate(timeout=60)
        check(p.returncode == 0, (p.returncode, err))
    finally:
        if p is not None and p.poll() is None:
            p.kill()
        d.close()
    check(results() == 8, os.listdir(out_dir))
    for f in glob.glob(os.path.join(out_dir, "*.json")):
        check(json.load(open(f))["schema"] == "rotor-result/1", f)
    with open(os.path.join(out_dir, "summary.csv")) as f:
        rows = list(csv.DictReader(f))
    check(len(rows) == 8 and all(r["status"] == "successful" for r in rows), rows)
    check(all(float(r["p2p_y [m]"]) > 0 for r in rows), rows)
    check({r["attitude"] for r in rows} == {"pitch", "yaw"}, rows)
    print("batch of 8 across a restart: %d results before it" % before)


def has_matplotlib():
    if not os.path.exists("/usr/bin/python3"):
        return False
    return subprocess.run(["/usr/bin/python3", "-c", "import matplotlib"],
                          capture_output=True).returncode == 0


def test_plot():
    c = client()
    work = tempfile.mkdtemp(dir=D.tmp.name)
    resp = os.path.join(work, "resp.json")
    job = c.submit(PAPER)
    c.wait(job["id"], timeout=30)
    with open(resp, "w") as f:
        json.dump(c.result(job["id"]), f)
    # Without matplotlib: exit status 3 and how to install it.
    code = ("import sys; sys.modules['matplotlib'] = None; sys.argv[0] = 'rotorclient'; "
            "from rotorclient.cli import main; sys.exit(main(['plot', %r, '-o', %r]))"
            % (resp, work))
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=CLIENT_PATH))
    check(p.returncode == 3 and "apt-get install python3-matplotlib" in p.stderr, p.stderr)
    if not has_matplotlib():
        print("SKIP plot PNGs: /usr/bin/python3 has no matplotlib")
        return
    camp = os.path.join(work, "camp.json")
    job = c.submit({"analysis": "campbell", "sweep": {"from": 0, "to": 3000, "step": 100}})
    c.wait(job["id"], timeout=30)
    with open(camp, "w") as f:
        json.dump(c.result(job["id"]), f)
    ub = os.path.join(work, "ub.json")
    job = c.submit(UNBALANCE)
    c.wait(job["id"], timeout=30)
    with open(ub, "w") as f:
        json.dump(c.result(job["id"]), f)
    for src, kinds in ((resp, ["orbit", "spectrum"]), (camp, ["campbell", "mode_shapes"]),
                       (ub, ["unbalance_response"])):
        rc, out, err = cli("plot", src, "-o", work, python="/usr/bin/python3")
        check(rc == 0, err)
        made = out.split()
        check([os.path.basename(m).rsplit("-", 1)[1] for m in made]
              == [k + ".png" for k in kinds], made)
        for m in made:
            with open(m, "rb") as f:
                check(f.read(8) == b"\x89PNG\r\n\x1a\n" and os.path.getsize(m) > 10000, m)
    rc, out, err = cli("plot", resp, "--kind", "campbell", "-o", work, python="/usr/bin/python3")
    check(rc == 1 and "no campbell" in err, (rc, err))


def main():
    global D
    if not os.path.exists(ROTORD):
        return run([], skip_reason="%s not built" % ROTORD)
    D = Daemon(ROTORD, token=TOKEN, args=["--workers", "2"]).start()
    try:
        return run([test_submit_wait_result, test_problem_exceptions, test_queue_full,
                    test_events_validate_preset, test_cli_commands,
                    test_map_failures_are_named, test_batch_summary_of_linear_analyses,
                    test_grid_expansion,
                    test_batch_jsonl_rerun_and_progress,
                    test_batch_survives_restart, test_plot])
    finally:
        D.close()


if __name__ == "__main__":
    sys.exit(main())
