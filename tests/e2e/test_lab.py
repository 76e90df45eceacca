"""rotorclient for a lab's own models, standard library only (the Python
the e2e runner uses has no numpy): batches on a custom three-disk model
(rub=on,off switches ITS disks, model paths and array elements as grid
axes, the summary CSV's units, regime, rub columns, error pointers and LF
line ends), Result objects without numpy, CSV through the client, the
presets list with today's fallback, and file errors named as such."""
import csv
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
CLIENT_PATH = os.path.join(ROOT, "clients", "python")
sys.path.insert(0, os.path.join(HERE, "..", "fake"))
sys.path.insert(0, CLIENT_PATH)
from harness import BUILD, Daemon, check, run_with_daemon  # noqa: E402
import rotorclient  # noqa: E402
from rotorclient import batch, regime  # noqa: E402

D = Daemon(os.path.join(BUILD, "rotord"), args=["--workers", "2"])
FAST = {"transient_revs": 30, "record_revs": 32, "steps_per_rev": 64}
with open(os.path.join(ROOT, "examples", "three-disk.json")) as f:
    THREE = json.load(f)
THREE["solver"] = FAST


def client():
    return rotorclient.Client("http://127.0.0.1:%d" % D.port)


def cli(*args, timeout=180):
    e = dict(os.environ, PYTHONPATH=CLIENT_PATH, ROTORD_URL="http://127.0.0.1:%d" % D.port)
    p = subprocess.run([sys.executable, "-m", "rotorclient"] + list(args), capture_output=True,
                       text=True, env=e, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def write_json(doc):
    f = tempfile.NamedTemporaryFile("w", suffix=".json", delete=False, dir=D.tmp.name)
    json.dump(doc, f)
    f.close()
    return f.name


def test_grid_rub_switches_the_models_own_disks():
    info = batch.ModelInfo(client())
    base = {k: v for k, v in THREE.items() if k != "rub"}   # no rub flags to copy from
    items = batch.grid(base, ["rub=on,off,d1+d3"], info)
    check([it[1]["rub"] for it in items] == [
        {"d1": True, "d2": True, "d3": True}, {"d1": False, "d2": False, "d3": False},
        {"d1": True, "d2": False, "d3": True}], [it[1]["rub"] for it in items])
    # the paper preset's own disks, asked of the daemon too
    items = batch.grid({"analysis": "response"}, ["rub=on"], info)
    check(items[0][1]["rub"] == {"disk1": True, "disk2": True}, items[0][1])
    try:
        batch.grid(base, ["rub=d4"], info)
        raise AssertionError("rub=d4 accepted")
    except ValueError as e:
        check("no disk d4" in str(e) and "d1, d2, d3" in str(e), e)
    try:
        batch.grid({"analysis": "response"}, ["rub=on"])   # no daemon, no flags
        raise AssertionError("rub without disks accepted")
    except ValueError as e:
        check("disks are not known" in str(e), e)


def test_grid_model_paths_and_array_elements():
    info = batch.ModelInfo(client())
    items = batch.grid(THREE, ["model.disks.d3.rub.mu=0.01,0.05",
                               "model.shaft.elements.2.L=0.07"], info)
    check(len(items) == 2, items)
    req = items[1][1]
    check(req["model"]["disks"]["d3"]["rub"]["mu"] == 0.05, req["model"]["disks"]["d3"])
    check(req["model"]["disks"]["d1"] == THREE["model"]["disks"]["d1"], "d1 changed")
    els = req["model"]["shaft"]["elements"]
    check(len(els) == 10 and els[2]["L"] == 0.07 and els[1]["L"] == 0.06, els)
    # the paper preset's elements come from the merged model (not in the request)
    items = batch.grid({"analysis": "response"}, ["model.shaft.elements.0.R=0.03"], info)
    els = items[0][1]["model"]["shaft"]["elements"]
    check(len(els) == 4 and els[0]["R"] == 0.03 and els[1]["R"] == 0.025, els)
    check(client().validate(items[0][1])["model"]["shaft"]["elements"][0]["R"] == 0.03)


def test_batch_summary_of_a_custom_model():
    """A 2 x 2 x 2 grid on the three-disk model plus an invalid and a diverging
    job: one result file each, and a summary with units in the header,
    regime, contact fraction and peak force per disk, the problem's cause
    and pointers for the failed ones, LF line ends."""
    out = os.path.join(D.tmp.name, "three")
    rc, so, se = cli("batch", "--base", write_json(THREE), "-o", out, "-j", "3", "--grid",
                     "attitude=pitch,yaw", "G=2.5,-1,5", "rub=on,off",
                     "solver.bound=1e-2,1e-7")
    check(rc == 1, (rc, se))   # the invalid and diverging jobs
    raw = open(os.path.join(out, "summary.csv"), "rb").read()
    check(b"\r" not in raw and raw.endswith(b"\n"), "line ends")
    rows = list(csv.DictReader(raw.decode().splitlines()))
    check(len(rows) == 24, len(rows))
    header = raw.decode().splitlines()[0].split(",")
    for col in ("p2p_x [m]", "p2p_y [m]", "peak_amp_y [m]", "regime", "d1 contact_fraction",
                "d3 max_normal_force [N]", "max_normal_force_max [N]", "wall [s]",
                "solver.bound [m]", "error_cause", "error_pointers"):
        check(col in header, (col, header))
    ok = [r for r in rows if r["status"] == "successful"]
    check(len(ok) == 8, [(r["name"], r["status"]) for r in rows])
    for r in ok:
        res = json.load(open(r["file"]))
        check(sorted(res["request"]["rub"]) == ["d1", "d2", "d3"], res["request"]["rub"])
        check(all(v == (r["rub"] == "on") for v in res["request"]["rub"].values()), r["name"])
        check(len(res["bearings"]) >= 2, res["bearings"])   # the dynamic bearing loads
        for b, load in res["bearings"].items():
            check(float(r["%s max_load [N]" % b]) == load["max"], (b, r, load))
        if r["rub"] == "on":
            for d in ("d1", "d2", "d3"):
                check(float(r["%s contact_fraction" % d]) == res["rub"][d]["contact_fraction"])
                check(float(r["%s max_normal_force [N]" % d])
                      == res["rub"][d]["max_normal_force"])
        else:
            check(r["d1 contact_fraction"] == "" and res["rub"] == {}, r)
        want = regime.classify(res["poincare"][0]["y"], res["orbit"][0]["stats"]["y"]["p2p"])[0]
        check(r["regime"] == want and r["regime"] in regime_labels(), (r["regime"], want))
    bad = [r for r in rows if "G=-1" in r["name"]]
    check(len(bad) == 8 and all(r["status"] == "invalid" and r["error_pointers"] == "/G"
                                and "/G:" in r["error"] for r in bad), bad[:1])
    diverged = [r for r in rows if "bound=1e-7" in r["name"] and "G=-1" not in r["name"]]
    check(len(diverged) == 8 and all(r["status"] == "failed" and r["error_cause"] == "diverged"
                                     and float(r["error_t [s]"]) >= 0 for r in diverged),
          diverged[:1])


def regime_labels():
    return {"period-1", "period-n", "quasi-periodic", "chaotic", "unresolved"}


def test_regime_port_agrees_with_core():
    """The client's regime rule labels each point of a bifurcation as core
    did (it is used for responses, which carry no label)."""
    c = client()
    job = c.submit({"analysis": "bifurcation", "attitude": "pitch", "G": 2,
                    "rub": {"disk1": True, "disk2": True},
                    "sweep": {"param": "speed", "from": 500, "to": 3000, "step": 250},
                    "solver": {"transient_revs": 20, "record_revs": 64, "steps_per_rev": 64}})
    c.wait(job["id"], timeout=120)
    b = c.result(job["id"])["bifurcation"]
    seen = set()
    for pts, reg, per, p2p in zip(b["points"], b["regime"], b["period"], b["p2p"]):
        if reg != "failed":
            check(regime.classify(pts, p2p) == (reg, per), (reg, per, regime.classify(pts, p2p)))
            seen.add(reg)
    check(len(seen) >= 2, seen)


def test_result_object_without_numpy():
    c = client()
    job = c.submit(dict(THREE, solver=FAST))
    c.wait(job["id"], timeout=60)
    r = c.result(job["id"])
    check(isinstance(r, rotorclient.Result) and isinstance(r, dict) and r["orbit"])
    try:
        import numpy  # noqa: F401
        have_numpy = True
    except ImportError:
        have_numpy = False
    o = r.orbit("d2")
    check(o.node == "d2" and len(o.x) == len(r["orbit"][1]["x"]), o.node)
    check(isinstance(o.x, list) != have_numpy, type(o.x))
    t = r.table("rub")
    check(list(t) == ["disk", "contact_fraction", "max_normal_force [N]"], list(t))
    check(list(t["disk"]) == ["d1", "d2", "d3"], t["disk"])
    check(r.tables() == ["orbit", "spectrum", "peaks", "poincare", "rub", "bearings"], r.tables())
    text = c.result_csv(job["id"], "rub")
    lines = text.splitlines()
    check(lines[0] == "disk,contact_fraction,max_normal_force [N]" and len(lines) == 4, lines)
    check(float(lines[2].split(",")[2]) == t["max_normal_force [N]"][1], lines)
    out = os.path.join(D.tmp.name, "rub.csv")
    rc, so, se = cli("result", job["id"], "--csv", "--table", "rub", "-o", out)
    check(rc == 0 and open(out).read() == text, se)
    rc, so, se = cli("result", job["id"], "--table", "rub")
    check(rc == 2 and "--table needs --csv" in se, (rc, se))


def test_presets_with_todays_fallback():
    """GET /v1/presets answers 404 on a daemon without it: the client makes
    the list from GET /v1/presets/paper."""
    s, h, _ = D.http("GET", "/v1/presets")
    presets = client().presets()
    names = [p["name"] for p in presets]
    check("paper" in names, presets)
    paper = [p for p in presets if p["name"] == "paper"][0]
    check(paper["disks"] == ["disk1", "disk2"] and paper["bearings"] == ["bearing1", "bearing2"],
          paper)
    if s == 404:
        check(presets == [paper], presets)


def test_missing_file_is_named_as_a_file():
    rc, so, se = cli("plot", "missing.json")
    check(rc == 1 and "missing.json: no such file" in se and "no such job" not in se, se)
    rc, so, se = cli("draw", "missing.json")
    check(rc == 1 and "no such file" in se, se)


if __name__ == "__main__":
    sys.exit(run_with_daemon([test_grid_rub_switches_the_models_own_disks,
                              test_grid_model_paths_and_array_elements,
                              test_batch_summary_of_a_custom_model,
                              test_regime_port_agrees_with_core,
                              test_result_object_without_numpy,
                              test_presets_with_todays_fallback,
                              test_missing_file_is_named_as_a_file], D))
