"""rotorclient's science side against a real rotord: numpy arrays,
to_dataframe equal to the daemon's CSV, plot functions that return figures
(PNG at a chosen dpi, PDF, SVG; the backend rule), the paper-ready
details (clearance circles, spectrum axis, titles, heat-map waterfall,
legends outside, Campbell damping ratio and extra lines, failed points
marked with reasons), the unbalance response (its table against the CSV
of the daemon and of build/rotor, failed speeds, the Bode plot), multi-shaft
documents, the model drawing, the pip-installable package and the example
notebook.

Needs numpy and matplotlib (pandas and nbconvert for two tests): the e2e
runner's python3 has neither, so this file re-runs itself under Debian's
/usr/bin/python3; without them there it says SKIP loudly."""
import os
import sys

try:
    import matplotlib
    import numpy as np
except ImportError:
    if os.path.exists("/usr/bin/python3") and os.path.realpath(sys.executable) != \
            os.path.realpath("/usr/bin/python3"):
        os.execv("/usr/bin/python3", ["/usr/bin/python3"] + sys.argv)
    print("SKIP test_plots.py: no numpy/matplotlib for %s "
          "(sudo apt-get install python3-numpy python3-matplotlib)" % sys.executable)
    print("0 passed, 0 failed")
    sys.exit(0)

import copy  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import shutil  # noqa: E402
import struct  # noqa: E402
import subprocess  # noqa: E402
import tempfile  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
CLIENT_PATH = os.path.join(ROOT, "clients", "python")
sys.path.insert(0, os.path.join(HERE, "..", "fake"))
sys.path.insert(0, CLIENT_PATH)
from harness import BUILD, Daemon, check, run_with_daemon  # noqa: E402
import rotorclient  # noqa: E402
from rotorclient import draw, plot  # noqa: E402

D = Daemon(os.path.join(BUILD, "rotord"), args=["--workers", "2"])
FAST = {"transient_revs": 20, "record_revs": 16, "steps_per_rev": 64}
RESPONSE = {"analysis": "response", "speed": 2400, "attitude": "pitch", "G": 5,
            "rub": {"disk1": True, "disk2": True}, "output": {"nodes": ["disk1", "disk2"]},
            "solver": FAST}
BIFURCATION = {"analysis": "bifurcation", "attitude": "pitch", "G": 2,
               "rub": {"disk1": True, "disk2": True},
               "sweep": {"param": "speed", "from": 500, "to": 3000, "step": 250},
               "solver": dict(FAST, bound=1.5e-4)}   # 1500 and 1750 rad/s diverge
WATERFALL = {"analysis": "waterfall", "speed": 2400, "attitude": "yaw",
             "rub": {"disk1": True, "disk2": True},
             "sweep": {"param": "G", "values": [2.5, 5, 7.5, 10]}, "solver": FAST}
CAMPBELL = {"analysis": "campbell", "sweep": {"from": 0, "to": 3000, "step": 100}}
# an overhung rotor on cross-coupled bearings: a forward mode unstable
# from 171 to 2121 rad/s (two stability thresholds)
_XBRG = {"type": "linear", "kxx": 5e6, "kyy": 6e6, "kxy": 1.3e5, "kyx": -1.3e5, "cxx": 300,
         "cyy": 300}
THRESHOLDS = {"analysis": "campbell", "preset": "none",
              "model": {"shaft": {"E": 2.1e11, "rho": 7800,
                                  "elements": [{"L": 0.1, "R": 0.02}] * 6},
                        "disks": {"d1": {"node": 3, "m": 5, "Id": 0.02, "Ip": 0.04},
                                  "d2": {"node": 7, "m": 10, "Id": 0.05, "Ip": 0.1}},
                        "bearings": {"b1": dict(_XBRG, node=1), "b2": dict(_XBRG, node=5)},
                        "damping": {"alpha": 0, "beta": 0}, "g": 0},
              "sweep": {"from": 0, "to": 3000, "step": 100}}
# linearised about the operating point in a pull-up on dampers; at G = 10
# every speed fails (the rings reach their clearance)
_SFD = {"R": 0.06477, "L": 0.02286, "c": 7.62e-5, "mu": 0.02797, "cavitation": "pi", "k": 2.5e7}
LOADED = {"analysis": "campbell", "attitude": "pitch", "G": 5, "linearisation": "loaded",
          "model": {"bearings": {"bearing1": {"ring": {"k": 0, "c": 0, "sfd": _SFD}},
                                 "bearing2": {"ring": {"k": 0, "c": 0, "sfd": _SFD}}}},
          "sweep": {"values": [500, 1500]}}
LOADED_FAILED = dict(LOADED, G=10)
UNBALANCE = {"analysis": "unbalance_response", "sweep": {"values": [300, 600, 900]},
             "output": {"nodes": ["disk1", "bearing1"]}}
UNBALANCE_HEADER = ["line", "ratio", "node", "speed [rad/s]", "x_amp [m]", "x_phase [rad]",
                    "y_amp [m]", "y_phase [rad]", "major [m]", "minor [m]", "whirl_index"]
REGIME_MAP = {"analysis": "regime_map", "attitude": "pitch", "rub": {"disk1": True, "disk2": True},
              "sweep": {"x": {"param": "speed", "values": [1200, 2400, 1800]},
                        "y": {"param": "G", "values": [4, 0]}}, "solver": FAST}
LINEAR = {"type": "linear", "kxx": 2e7, "kyy": 2e7, "cxx": 2000, "cyy": 2000}
PERIODIC = {"analysis": "periodic", "speed": 1000, "solver": {"transient_revs": 40}}
CONTINUATION = {"analysis": "continuation", "speed": 2500, "attitude": "pitch", "G": 5,
                "rub": {"disk1": True, "disk2": True},
                "model": {"bearings": {"bearing1": LINEAR, "bearing2": LINEAR},
                          "disks": {"disk1": {"rub": {"mu": 0}}, "disk2": {"rub": {"mu": 0}}}},
                "sweep": {"param": "rub.delta", "from": 1.4e-5, "to": 1.7e-5, "step": 2e-7,
                          "doubled": True}}   # a period doubling at 1.544e-5 m
EXPONENTS = dict(RESPONSE, output={"lyapunov": 2})
BIF_EXPONENTS = {"analysis": "bifurcation", "output": {"lyapunov": 2}, "solver": FAST,
                 "sweep": {"param": "speed", "from": 1000, "to": 1200, "step": 100}}
CRITICAL_MAP = {"analysis": "critical_speed_map", "sweep": {"points": 11}}
TWIN_MAP = {"analysis": "critical_speed_map", "preset": "twin-spool",
            "sweep": {"values": [1e7, 1e8], "speeds": {"from": 0, "to": 1500, "step": 100}}}
FREQUENCY = {"analysis": "frequency_response", "speed": 1000,
             "sweep": {"from": 0, "to": 2000, "step": 50, "input": "disk1.x"},
             "output": {"nodes": ["disk1", "disk2"]}}
RESULTS = {}


def result(name):
    """The result of one of the requests above (run once)."""
    if name not in RESULTS:
        c = rotorclient.Client("http://127.0.0.1:%d" % D.port)
        job = c.submit(globals()[name])
        c.wait(job["id"], timeout=120)
        RESULTS[name] = (job["id"], c.result(job["id"]))
    return RESULTS[name][1]


def job_id(name):
    result(name)
    return RESULTS[name][0]


def client():
    return rotorclient.Client("http://127.0.0.1:%d" % D.port)


def legend_outside(fig, ax):
    fig.canvas.draw()
    leg = ax.get_legend()
    if leg is None:
        return False
    return leg.get_window_extent().x0 >= ax.get_window_extent().x1 - 1


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    check(head[:8] == b"\x89PNG\r\n\x1a\n", path)
    return struct.unpack(">II", head[16:24])


def by_gid(fig, gid):
    return [a for a in fig.findobj() if hasattr(a, "get_gid") and a.get_gid() == gid]


def test_numpy_arrays_and_nan():
    r = result("RESPONSE")
    o = r.orbit("disk2")
    check(isinstance(o.x, np.ndarray) and o.x.dtype == float and o.x.shape == o.t.shape, o.x)
    check(o.x[0] == r["orbit"][1]["x"][0])
    c = result("CAMPBELL")
    col = c.table("campbell")["freq [rad/s]"]
    nulls = sum(f is None for m in c["campbell"]["modes"] for f in m["freq"])
    check(isinstance(col, np.ndarray) and int(np.isnan(col).sum()) == nulls, nulls)


def test_to_dataframe_equals_the_daemons_csv():
    import importlib.util
    if importlib.util.find_spec("pandas") is None:
        print("SKIP to_dataframe: no pandas (sudo apt-get install python3-pandas)")
        return
    c = client()
    for name, tables in (("RESPONSE", ["orbit", "spectrum", "peaks", "poincare", "rub",
                                       "bearings"]),
                         ("BIFURCATION", [None, "failures"]), ("WATERFALL", [None]),
                         ("CAMPBELL", [None, "campbell_shapes", "campbell_support_shapes",
                                       "campbell_crossings"]),
                         ("THRESHOLDS", ["campbell_thresholds"]),
                         ("LOADED", ["operating_points"]),
                         ("LOADED_FAILED", ["operating_points", "failures"]),
                         ("REGIME_MAP", [None, "failures"]),
                         ("PERIODIC", [None, "poincare"]),
                         ("CONTINUATION", [None, "bifurcation_points", "multipliers"]),
                         ("EXPONENTS", ["lyapunov"]), ("BIF_EXPONENTS", ["lyapunov"]),
                         ("CRITICAL_MAP", [None, "support_intersections", "failures"]),
                         ("FREQUENCY", [None, "frequency_peaks", "failures"]),
                         ("UNBALANCE", [None, "unbalance_response", "unbalance_peaks",
                                        "failures"])):
        r = result(name)
        for t in tables:
            same_frame(r.to_dataframe(t), c.result_csv(job_id(name), t), (name, t))
    check(len(result("BIFURCATION").to_dataframe("failures")) == 2)
    # the stability tables hold the document's rows
    br = result("CONTINUATION").to_dataframe()
    cont = result("CONTINUATION")["continuation"]
    check(list(br["branch"]).count("primary") == len(cont["values"]) and
          list(br["branch"]).count("doubled") == len(cont["doubled"]["values"]) > 0, br["branch"])
    bp = result("CONTINUATION").to_dataframe("bifurcation_points")
    check(list(bp["type"]) == ["period-doubling"] and abs(bp["rub.delta [m]"][0] - 1.544e-5) < 1e-8,
          bp)
    fm = result("PERIODIC").to_dataframe()
    check(list(fm.columns) == ["k", "re", "im", "modulus", "argument"] and
          len(fm) == len(result("PERIODIC")["periodic"]["multipliers"]) and
          fm["modulus"].is_monotonic_decreasing, fm.head())
    check(len(result("BIF_EXPONENTS").to_dataframe("lyapunov")) == 3 * 2)


def same_frame(a, text, what):
    """The DataFrame a equals the CSV text read by pandas: columns, rows,
    numbers to the last bit (NaN for an empty field), text as text."""
    import pandas as pd
    b = pd.read_csv(io.StringIO(text), float_precision="round_trip", keep_default_na=False,
                    na_values=[""])
    check(list(a.columns) == list(b.columns) and len(a) == len(b),
          (what, list(a.columns), list(b.columns), len(a), len(b)))
    for col in a.columns:
        x, y = a[col], b[col]
        if x.dtype.kind == "f" or y.dtype.kind == "f":
            # a text column with every field empty reads back as NaN
            x = x.replace("", np.nan) if x.dtype.kind == "O" else x
            check(np.array_equal(x.astype(float), y.astype(float), equal_nan=True), (what, col))
        else:
            check([("" if v is None or v != v else str(v)) for v in x]
                  == [("" if v != v else str(v)) for v in y], (what, col))


def unbalance_with_a_failure():
    """The UNBALANCE result with its second speed failed, as the daemon
    writes one: null in every array there, a failures entry."""
    r = copy.deepcopy(result("UNBALANCE"))
    u = r["unbalance_response"]
    for line in u["lines"]:
        for e in line["nodes"]:
            for k in ("x_amp", "x_phase", "y_amp", "y_phase", "major", "minor", "whirl_index"):
                e[k][1] = None
    u["failures"] = [{"index": 1, "value": 600.0,
                      "problem": {"title": "Run failed", "cause": "singular",
                                  "detail": "the dynamic stiffness is singular, at 600"}}]
    return rotorclient.Result(r)


def test_unbalance_response_table():
    """The unbalance response's table: the default, columns and rows as the
    CSV of the daemon (to_dataframe, above) and of build/rotor csv, with a
    failed speed's empty fields and the failures table too."""
    r = result("UNBALANCE")
    check(r.analysis == "unbalance_response" and r.default_table() == "unbalance_response" and
          r.param == "speed", (r.analysis, r.default_table()))
    check(r.tables() == ["failures", "unbalance_response", "unbalance_peaks"], r.tables())
    t = r.table()
    check(list(t) == UNBALANCE_HEADER, list(t))
    check(t["node"] == ["disk1"] * 3 + ["bearing1"] * 3 and t["line"] == ["1x"] * 6, t["node"])
    line = r["unbalance_response"]["lines"][0]
    check(np.array_equal(t["major [m]"], line["nodes"][0]["major"] + line["nodes"][1]["major"]))
    check(list(t["speed [rad/s]"]) == [300, 600, 900] * 2, t["speed [rad/s]"])
    u = r.unbalance("bearing1")
    check(isinstance(u.major, np.ndarray) and u.line == "1x" and u.ratio == 1 and
          list(u.speed) == [300, 600, 900] and u.major[2] == line["nodes"][1]["major"][2], u)
    check(u.label == "bearing1 (shaft node 1)" and r.unbalance().node == "disk1", u.label)
    try:
        r.unbalance("disk2")
        raise AssertionError("a node that is not output")
    except KeyError as e:
        check("disk1, bearing1" in str(e), e)
    import importlib.util
    if importlib.util.find_spec("pandas") is None:
        print("SKIP unbalance tables offline: no pandas")
        return
    bad = unbalance_with_a_failure()
    check([f["value"] for f in bad.failures] == [600.0], bad.failures)
    path = os.path.join(D.tmp.name, "unbalance-failed.json")
    with open(path, "w") as f:
        json.dump(bad, f)
    for table in (None, "unbalance_response", "failures"):
        p = subprocess.run([os.path.join(BUILD, "rotor"), "csv", path] +
                           (["--table", table] if table else []), capture_output=True, text=True)
        check(p.returncode == 0, p.stderr)
        same_frame(bad.to_dataframe(table), p.stdout, ("rotor csv", table))
    df = bad.to_dataframe()
    check(int(df["major [m]"].isna().sum()) == 2 and df["major [m]"].isna().tolist()
          == [False, True, False] * 2, df)
    fl = bad.to_dataframe("failures")
    check(list(fl["speed [rad/s]"]) == [600.0] and list(fl["cause"]) == ["singular"], fl)


def test_figures_returned_and_saved_as_png_pdf_svg():
    r = result("RESPONSE")
    import matplotlib.figure
    work = tempfile.mkdtemp(dir=D.tmp.name)
    fig = plot.orbit(r, figsize=(4, 3))
    check(isinstance(fig, matplotlib.figure.Figure), type(fig))
    check(png_size(plot.save(fig, os.path.join(work, "a.png"), dpi=50)) == (200, 150))
    check(png_size(plot.save(fig, os.path.join(work, "b.png"), dpi=200)) == (800, 600))
    with open(plot.save(fig, os.path.join(work, "c.pdf")), "rb") as f:
        check(f.read(5) == b"%PDF-")
    with open(plot.save(fig, os.path.join(work, "d.svg"))) as f:
        check("<svg" in f.read(2000))
    try:
        plot.save(fig, os.path.join(work, "e.jpg"))
        raise AssertionError("jpg accepted")
    except ValueError as e:
        check(".png, .pdf or .svg" in str(e))
    # the CLI: formats and dpi
    path = os.path.join(work, "resp.json")
    with open(path, "w") as f:
        json.dump(r, f)
    p = subprocess.run([sys.executable, "-m", "rotorclient", "plot", path, "-o", work,
                        "--format", "png,pdf,svg", "--dpi", "80"], capture_output=True,
                       text=True, env=dict(os.environ, PYTHONPATH=CLIENT_PATH))
    made = sorted(os.path.basename(x) for x in p.stdout.split())
    check(p.returncode == 0 and made == sorted("resp-%s.%s" % (k, e) for k in ("orbit", "spectrum")
                                               for e in ("png", "pdf", "svg")), (made, p.stderr))


def test_backend_rule():
    """Agg only when there is neither a display nor a Jupyter kernel."""
    code = ("import sys, matplotlib; calls = []; matplotlib.use = lambda b, **k: calls.append(b)\n"
            "if sys.argv[1] == 'kernel': sys.modules['ipykernel'] = type(sys)('ipykernel')\n"
            "from rotorclient import plot; plot._pyplot(); print(calls)")
    env = {k: v for k, v in os.environ.items()
           if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MPLBACKEND")}
    env["PYTHONPATH"] = CLIENT_PATH
    for case, extra, want in (("plain", {}, "['Agg']"), ("display", {"DISPLAY": ":7"}, "[]"),
                              ("kernel", {}, "[]"), ("plain", {"MPLBACKEND": "svg"}, "[]")):
        p = subprocess.run([sys.executable, "-c", code, case], capture_output=True, text=True,
                           env=dict(env, **extra))
        check(p.stdout.strip() == want, (case, extra, p.stdout, p.stderr))


def test_orbit_clearance_circles():
    r = result("RESPONSE")
    fig = plot.orbit(r)
    for disk in ("disk1", "disk2"):
        circle = by_gid(fig, "clearance-" + disk)
        check(len(circle) == 1, disk)
        delta = r["request"]["model"]["disks"][disk]["rub"]["delta"]
        st = r["model"]["static"][disk]
        check(abs(circle[0].get_radius() - delta * 1e6) < 1e-9, circle[0].get_radius())
        cx, cy = circle[0].center
        check(abs(cx - st["x"] * 1e6) < 1e-9 and abs(cy - st["y"] * 1e6) < 1e-9, (cx, cy, st))
        centre = by_gid(fig, "stator-" + disk)[0].get_xydata()[0]
        check(np.allclose(centre, [st["x"] * 1e6, st["y"] * 1e6]), centre)
    check(legend_outside(fig, fig.axes[0]), "orbit legend inside the data")
    # stator "axis": centre (0, 0); rub off on disk2: no circle
    axis = copy.deepcopy(r)
    axis["request"]["model"]["disks"]["disk1"]["rub"]["stator"] = "axis"
    axis["request"]["rub"]["disk2"] = False
    fig = plot.orbit(axis)
    check(tuple(by_gid(fig, "clearance-disk1")[0].center) == (0.0, 0.0))
    check(by_gid(fig, "clearance-disk2") == [])
    custom = copy.deepcopy(r)
    custom["request"]["model"]["disks"]["disk1"]["rub"]["stator"] = {"x": 1e-5, "y": -2e-5}
    check(np.allclose(by_gid(plot.orbit(custom), "clearance-disk1")[0].center, (10, -20)))


def test_spectrum_axis_and_log():
    r = result("RESPONSE")
    fig = plot.spectrum(r)
    ax = fig.axes[0]
    spec = r["spectrum"][0]
    top = max(max(spec["amp_x"]), max(spec["amp_y"]))
    sig = [p["order"] for p in spec["peaks_x"] + spec["peaks_y"] if p["amp"] >= 0.01 * top]
    lo, hi = ax.get_xlim()
    check(lo == 0 and max(sig) < hi < spec["order"][-1], (hi, max(sig), spec["order"][-1]))
    check(ax.get_yscale() == "linear" and plot.spectrum(r, log=True).axes[0].get_yscale() == "log")
    check(plot.spectrum(r, max_order=3).axes[0].get_xlim()[1] == 3)
    check(legend_outside(fig, ax), "spectrum legend inside")


def test_titles_state_the_conditions():
    t = plot.title(result("WATERFALL"))
    check("G swept 2.5…10" in t and "yaw" in t and "Ω = 2400 rad/s" in t, t)
    check("G = 0" not in t and "G=0" not in t, t)
    t = plot.title(result("RESPONSE"))
    check(t.startswith("Ω = 2400 rad/s · pitch, G = 5 · rub disk1, disk2"), t)
    t = plot.title(result("BIFURCATION"))
    check(t.startswith("speed Ω swept 500…3000 rad/s (11 points) · pitch, G = 2"), t)
    check("Ω = " not in t, t)
    t = plot.title(result("CAMPBELL"))
    check("speed Ω swept 0…3000 rad/s" in t and "rub" not in t, t)
    t = plot.title(result("UNBALANCE"))
    check(t == "speed Ω swept 300…900 rad/s (3 points)", t)   # linear: no rub, no run speed


def test_waterfall_is_a_heat_map():
    r = copy.deepcopy(result("WATERFALL"))
    w = r["waterfall"]
    fig = plot.waterfall(r)
    mesh = by_gid(fig, "waterfall-map")
    check(len(mesh) == 1, "no heat map")
    shape = (len(w["values"]), len(w["order"]))
    arr = mesh[0].get_array()   # matplotlib 3.6 keeps it flat
    check(arr.size == shape[0] * shape[1], arr.shape)
    arr = arr.reshape(shape)
    check(np.allclose(arr[1], np.array(w["amp_y"][1]) * 1e6), "row 1 is not G = 5")
    # a failed point: its row is empty (masked) and marked at its value
    w["amp_y"][2] = []
    w["failures"] = [{"index": 2, "value": 7.5, "problem": {"cause": "diverged", "t": 0.1,
                                                              "whirl": "backward",
                                                              "detail": "diverged"}}]
    fig = plot.waterfall(r, log=True)
    arr = by_gid(fig, "waterfall-map")[0].get_array().reshape(shape)
    check(np.ma.getmaskarray(arr)[2].all() and not np.ma.getmaskarray(arr)[1].all())
    pts = by_gid(fig, "failed-points")[0].get_offsets()
    check(list(np.asarray(pts)[:, 1]) == [7.5], pts)
    check("G = 7.5: diverged at t = 0.1 s, whirl backward" in
          by_gid(fig, "failure-reasons")[0].get_text())


def test_regime_map_heat_map_png_and_pdf():
    r = result("REGIME_MAP")
    mp = r["regime_map"]
    fig = plot.regime_map(r)
    mesh = by_gid(fig, "regime-map")
    check(len(mesh) == 1, "no heat map")
    labels = sorted({lab for row in mp["regime"] for lab in row})
    # cells sorted by x and y: row 0 is G = 0 (the request's second row)
    arr = mesh[0].get_array().reshape(2, 3)
    want = [[labels.index(mp["regime"][iy][ix]) for ix in (0, 2, 1)] for iy in (1, 0)]
    check(arr.tolist() == want, (arr.tolist(), want))
    ax = fig.axes[0]
    check(legend_outside(fig, ax), "legend inside the data")
    check(ax.get_xlabel() == "speed Ω (rad/s)" and ax.get_ylabel() == "maneuver load G",
          (ax.get_xlabel(), ax.get_ylabel()))
    work = tempfile.mkdtemp()
    paths = plot.plot_result(r, work, stem="map", formats=("png", "pdf"))
    check(sorted(os.path.basename(p) for p in paths) == ["map-regime_map.pdf",
                                                         "map-regime_map.png"], paths)
    shutil.rmtree(work)


def test_failed_points_marked_counted_and_explained():
    r = result("BIFURCATION")
    failures = r["bifurcation"]["failures"]
    check([f["value"] for f in failures] == [1500, 1750], failures)
    fig = plot.bifurcation(r)
    marks = by_gid(fig, "failed-points")
    check(len(marks) == 1 and list(np.asarray(marks[0].get_offsets())[:, 0]) == [1500, 1750])
    check(marks[0].get_label() == "failed (2 of 11)", marks[0].get_label())
    text = by_gid(fig, "failure-reasons")[0].get_text()
    for f in failures:
        check("speed = %g rad/s: diverged at t = %.4g s, whirl %s" % (
            f["value"], f["problem"]["t"], f["problem"]["whirl"]) in text, text)
    check(legend_outside(fig, fig.axes[0]), "bifurcation legend inside")
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    check("failed (2 of 11)" in labels, labels)


def test_campbell_damping_ratio_and_lines():
    r = result("CAMPBELL")
    fig = plot.campbell(r)
    zeta_ax = [a for a in fig.axes if a.get_gid() == "zeta-axes"]
    check(len(zeta_ax) == 1, "no damping ratio panel")
    modes = r["campbell"]["modes"]
    lines = [l for l in zeta_ax[0].get_lines() if len(l.get_xdata()) == len(r["campbell"]["speeds"])]
    check(len(lines) == len(modes), (len(lines), len(modes)))
    check(np.allclose(lines[0].get_ydata(), [np.nan if z is None else z for z in modes[0]["zeta"]],
                      equal_nan=True))
    check(by_gid(fig, "line-0.5x") == [] and len(by_gid(fig, "line-1x")) == 1)
    fig = plot.campbell(r, lines=(0.5, 1, 2), zeta=False)
    two = by_gid(fig, "line-2x")[0]
    check(len(fig.axes) == 1 and len(by_gid(fig, "line-0.5x")) == 1)
    check(np.allclose(two.get_ydata(), [0, 2 * 3000]), two.get_ydata())
    check(legend_outside(fig, fig.axes[0]), "campbell legend inside")
    # the stability thresholds: x at an onset, + where the mode is stable again
    r = result("THRESHOLDS")
    th = r["campbell"]["stability_thresholds"]
    check(len(th) == 2 and len(r.to_dataframe("campbell_thresholds")) == 2, th)
    fig = plot.campbell(r)
    for i, t in enumerate(th):
        mark = by_gid(fig, "threshold-%d" % i)
        check(len(mark) == 1 and mark[0].get_marker() == ("x" if t["onset"] else "+") and
              np.allclose([mark[0].get_xdata()[0], mark[0].get_ydata()[0]], [t["speed"], t["freq"]]),
              (i, t))
    labels = [x.get_text() for x in fig.axes[0].get_legend().get_texts()]
    check("instability onset" in labels and "stable again" in labels, labels)


def test_mode_shapes_plot():
    """The mode shapes at the critical speeds: one curve per forward
    crossing, the signed semi-major axis against z (1 at its largest node),
    the rings marked at their bearings, drawn by plot_result with the
    Campbell diagram."""
    r = result("CAMPBELL")
    c = r["campbell"]
    fw = [x for x in c["crossings"] if x["whirl"] == "forward"]
    fig = plot.mode_shapes(r)
    curves = [by_gid(fig, "shape-%d-shaft" % i) for i in range(len(fw))]
    check(len(fw) >= 2 and all(len(cv) == 1 for cv in curves), (len(fw), curves))
    z = [n["z"] for n in c["shape_nodes"]]
    for x, (line,) in zip(fw, curves):
        y = list(line.get_ydata())
        check(list(line.get_xdata()) == z and max(abs(v) for v in y) == max(x["shape"]["major"]),
              y)
        check(all(abs(a) == m for a, m in zip(y, x["shape"]["major"])), y)
    # the paper's two bearing rings, at their bearings' z, in the same scale
    sn = c["support_nodes"]
    check([n["node"] for n in sn] == ["bearing1.ring", "bearing2.ring"], sn)
    for i, x in enumerate(fw):
        for k, n in enumerate(sn):
            (mark,) = by_gid(fig, "support-%d-%s" % (i, n["node"]))
            check(mark.get_xdata()[0] == n["z"] and
                  abs(mark.get_ydata()[0]) == x["shape"]["supports"]["major"][k], (i, n))
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    check(labels.count("ring") == 1, labels)
    check(legend_outside(fig, fig.axes[0]), "mode shapes legend inside")
    work = os.path.join(D.tmp.name, "shapes")
    paths = plot.plot_result(r, work, stem="c", formats=("png",))
    check(sorted(os.path.basename(p) for p in paths) == ["c-campbell.png", "c-mode_shapes.png"],
          paths)


def test_critical_speed_map_plot():
    """The critical speed map: one log-log curve per mode (its speed at
    each stiffness, null a gap), each swept bearing's kxx and kyy against
    speed, a circle at each intersection; plot_result draws it."""
    r = result("CRITICAL_MAP")
    c = r["critical_speed_map"]
    fig = plot.critical_speed_map(r)
    ax = fig.axes[0]
    check(ax.get_xscale() == "log" and ax.get_yscale() == "log", "not log-log")
    check(len(c["modes"]) >= 2, c["modes"])
    for j, m in enumerate(c["modes"]):
        (line,) = by_gid(fig, "csm-mode-%d" % j)
        check(np.allclose(line.get_xdata(), c["stiffness"]) and
              np.allclose(line.get_ydata(), [np.nan if v is None else v for v in m["speed"]],
                          equal_nan=True), j)
    for s in c["support"]:
        (kx,) = by_gid(fig, "csm-support-%s-kxx" % s["bearing"])
        check(np.allclose(kx.get_xdata(), s["kxx"]) and
              np.allclose(kx.get_ydata(), c["speeds"]), s["bearing"])
    for n, x in enumerate(c["intersections"]):
        (pt,) = by_gid(fig, "csm-intersection-%d" % n)
        check(list(pt.get_xdata()) == [x["stiffness"]] and list(pt.get_ydata()) == [x["speed"]],
              x)
    check(len(c["intersections"]) >= 4, c["intersections"])
    check(legend_outside(fig, fig.axes[0]), "critical speed map legend inside")
    # two spools: the HP line's critical speeds dashed, per rank
    tw = result("TWIN_MAP")
    ln = tw["critical_speed_map"]["lines"][0]
    fig2 = plot.critical_speed_map(tw)
    (curve,) = by_gid(fig2, "csm-line-1.3x-0")
    check(list(curve.get_ydata()) == [row[0]["speed"] for row in ln["critical"]] and
          curve.get_linestyle() == "--", curve.get_ydata())
    paths = plot.plot_result(r, os.path.join(D.tmp.name, "csm"), stem="m", formats=("png", "pdf"))
    check(sorted(os.path.basename(p) for p in paths) ==
          ["m-critical_speed_map.pdf", "m-critical_speed_map.png"], paths)


def test_frequency_response_plot():
    """The receptances: x solid, y dashed per node (m/N, log) against the
    excitation frequency, their phases below, their resonance peaks marked
    with the Q factor; plot_result draws it."""
    r = result("FREQUENCY")
    peaks = 0
    fr = r["frequency_response"]
    fig = plot.frequency_response(r)
    ax = fig.axes[0]
    check(ax.get_yscale() == "log" and ax.get_ylabel() == "receptance to a force at disk1.x (m/N)",
          ax.get_ylabel())
    for e in fr["nodes"]:
        for comp in ("x", "y"):
            (amp,) = by_gid(fig, "frf-%s-%s" % (e["node"], comp))
            (ph,) = by_gid(fig, "frf-%s-%s-phase" % (e["node"], comp))
            check(np.allclose(amp.get_xdata(), fr["frequencies"]) and
                  np.allclose(amp.get_ydata(), e[comp + "_amp"]), (e["node"], comp))
            check(len(ph.get_ydata()) == len(fr["frequencies"]), comp)
            # each resonance peak: a mark at its frequency and amplitude
            for k, pk in enumerate(e[comp + "_peaks"]):
                (mk,) = by_gid(fig, "frf-%s-%s-peak-%d" % (e["node"], comp, k))
                check(list(mk.get_xdata()) == [pk["frequency"]] and
                      list(mk.get_ydata()) == [pk["amplitude"]], (e["node"], comp, k))
                peaks += 1
    check(peaks >= 2 and any(t.get_text().startswith("Q ") for t in ax.texts), peaks)
    check(legend_outside(fig, ax), "frequency response legend inside")
    check("Ω = 1000 rad/s" in ax.get_title() and "frequency ω swept 0…2000 rad/s" in ax.get_title(),
          ax.get_title())
    paths = plot.plot_result(r, os.path.join(D.tmp.name, "frf"), stem="f", formats=("png",))
    check([os.path.basename(p) for p in paths] == ["f-frequency_response.png"], paths)


def test_unbalance_bode_plot_png_and_pdf():
    """The Bode plot: semi-major axis (µm, log) and the phase of x (degrees)
    against speed, one curve per node; the CLI writes it as PNG and PDF; a
    failed speed is a gap, marked and explained."""
    r = result("UNBALANCE")
    fig = plot.unbalance_response(r)
    nodes = r["unbalance_response"]["lines"][0]["nodes"]
    ax = fig.axes[0]
    phase_ax = [a for a in fig.axes if a.get_gid() == "phase-axes"]
    check(ax.get_yscale() == "log" and len(phase_ax) == 1, "no log amplitude or no phase panel")
    check(ax.get_ylabel() == "orbit semi-major axis (µm)" and
          phase_ax[0].get_xlabel() == "speed Ω (rad/s)", (ax.get_ylabel(), phase_ax[0].get_xlabel()))
    for e in nodes:
        amp = by_gid(fig, "bode-1x-" + e["node"])
        ph = by_gid(fig, "bode-1x-%s-phase" % e["node"])
        check(len(amp) == 1 and len(ph) == 1, e["node"])
        check(np.allclose(amp[0].get_xdata(), [300, 600, 900]), amp[0].get_xdata())
        check(np.allclose(amp[0].get_ydata(), np.array(e["major"]) * 1e6), amp[0].get_ydata())
        check(np.allclose(ph[0].get_ydata(), np.unwrap(e["x_phase"]) * 180 / np.pi),
              (ph[0].get_ydata(), e["x_phase"]))
        # each resonance peak marked where the document puts it, with its band
        check(len(e["peaks"]) >= 1, e["peaks"])
        for k, pk in enumerate(e["peaks"]):
            mk = by_gid(fig, "bode-1x-%s-peak-%d" % (e["node"], k))
            band = by_gid(fig, "bode-1x-%s-band-%d" % (e["node"], k))
            check(len(mk) == 1 and list(mk[0].get_xdata()) == [pk["speed"]] and
                  list(mk[0].get_ydata()) == [pk["amplitude"] * 1e6], (mk, pk))
            check(len(band) == 1 and list(band[0].get_xdata()) == pk["half_power"], (band, pk))
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    check(labels == ["disk1 (shaft node 2)", "bearing1 (shaft node 1)"], labels)
    check(legend_outside(fig, ax), "Bode legend inside")
    check(ax.get_title().startswith("Unbalance response: speed Ω swept 300…900 rad/s"), ax.get_title())
    # the phase wraps at ±180 in the document: drawn continuous, or as given
    got = plot.unwrap_degrees([math.radians(170), math.radians(-175), None, math.radians(-100)])
    check(np.allclose(got, [170, 185, np.nan, 260], equal_nan=True), got)
    raw = by_gid(plot.unbalance_response(r, unwrap=False), "bode-1x-disk1-phase")[0]
    check(np.allclose(raw.get_ydata(), np.degrees(nodes[0]["x_phase"])), raw.get_ydata())
    # a failed speed: a gap in each curve, a cross at 600 rad/s, its reason
    bad = unbalance_with_a_failure()
    fig = plot.unbalance_response(bad)
    check(np.isnan(by_gid(fig, "bode-1x-disk1")[0].get_ydata()[1]))
    marks = by_gid(fig, "failed-points")
    check(len(marks) == 1 and list(np.asarray(marks[0].get_offsets())[:, 0]) == [600.0] and
          marks[0].get_label() == "failed (1 of 3)", marks and marks[0].get_label())
    check("speed = 600 rad/s: singular" in by_gid(fig, "failure-reasons")[0].get_text())
    # plot_result and the CLI: PNG and PDF under the kind's name
    work = tempfile.mkdtemp(dir=D.tmp.name)
    paths = plot.plot_result(r, work, stem="ub", formats=("png", "pdf"))
    check(sorted(os.path.basename(p) for p in paths) == ["ub-unbalance_response.pdf",
                                                         "ub-unbalance_response.png"], paths)
    src = os.path.join(work, "bode.json")
    with open(src, "w") as f:
        json.dump(r, f)
    p = subprocess.run([sys.executable, "-m", "rotorclient", "plot", src, "-o", work, "--format",
                        "png,pdf", "--dpi", "60", "--kind", "unbalance_response"],
                       capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=CLIENT_PATH))
    made = p.stdout.split()
    check(p.returncode == 0 and [os.path.basename(m) for m in made] ==
          ["bode-unbalance_response.png", "bode-unbalance_response.pdf"], (made, p.stderr))
    check(png_size(made[0]) == (9 * 60, int(6.5 * 60)), png_size(made[0]))
    with open(made[1], "rb") as f:
        check(f.read(5) == b"%PDF-")


def multishaft_result():
    """A result of the several-shaft shapes (docs: shapes of the coming core)
    built from a real one: entries name their shaft, peaks carry labels, an
    unknown regime label, campbell lines."""
    r = copy.deepcopy(result("RESPONSE"))
    r["request"]["model"] = MULTI_MODEL
    r["request"]["rub"] = {"d1": True, "d2": False}
    r["model"]["static"]["d1"] = {"x": 0.0, "y": -1e-5}
    for member in ("orbit", "spectrum", "poincare"):
        r[member][0].update(node="d1", shaft="lp", shaft_node=2)
        r[member][1].update(node="hp.node3", shaft="hp", shaft_node=3)
    r["spectrum"][0]["peaks_y"][0]["label"] = "1 + r_hp"
    return r


MULTI_MODEL = {
    "shafts": {"lp": {"E": 2.1e11, "rho": 7800, "z0": 0, "speed_ratio": 1,
                      "elements": [{"L": 0.1, "R": 0.015}] * 6},
               "hp": {"E": 2.1e11, "rho": 7800, "z0": 0.15, "speed_ratio": 1.5,
                      "elements": [{"L": 0.08, "R": 0.03, "r": 0.02}] * 4}},
    "disks": {"d1": {"shaft": "lp", "node": 2, "m": 10, "Id": 0.02, "Ip": 0.04,
                     "rub": {"delta": 5e-5, "k_o": 1e7, "mu": 0.1, "stator": "rest"}},
              "d2": {"shaft": "hp", "node": 3, "m": 8, "Id": 0.03, "Ip": 0.05}},
    "bearings": {"b1": {"shaft": "lp", "node": 1, "type": "linear", "kxx": 1e7, "kyy": 1e7},
                 "b2": {"shaft": "lp", "node": 7, "type": "linear", "kxx": 1e7, "kyy": 1e7},
                 "b3": {"between": [{"shaft": "lp", "node": 5}, {"shaft": "hp", "node": 4}],
                        "type": "linear", "kxx": 1e7, "kyy": 1e7},
                 "b4": {"shaft": "hp", "node": 1, "type": "ball", "ring": {"m": 2}}},
    "damping": {"zeta1": 0.02, "zeta2": 0.02}, "g": 9.81}


def test_several_shafts_documents():
    r = multishaft_result()
    fig = plot.orbit(r)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    check("d1 (lp node 2)" in labels and "hp.node3" in labels, labels)
    check(len(by_gid(fig, "clearance-d1")) == 1 and by_gid(fig, "clearance-hp.node3") == [])
    fig = plot.spectrum(r)
    check(fig.axes[0].get_legend().get_title().get_text() == "d1 (lp node 2)")
    check("1 + r_hp" in [t.get_text() for t in fig.axes[0].texts])
    b = copy.deepcopy(result("BIFURCATION"))
    b["bifurcation"]["regime"][0] = "quasi-periodic-forcing"
    fig = plot.bifurcation(b)
    got = by_gid(fig, "regime-quasi-periodic-forcing")
    check(len(got) == 1 and matplotlib.colors.to_hex(got[0].get_facecolor()[0]) == plot.OTHER_REGIME)
    c = copy.deepcopy(result("CAMPBELL"))
    c["campbell"]["lines"] = [{"ratio": 1.5, "label": "1.5x", "shafts": ["hp"],
                               "crossings": [], "critical_speeds": []}]
    fig = plot.campbell(c)
    check(len(by_gid(fig, "line-1.5x")) == 1)
    fig = draw.draw({"analysis": "response", "model": MULTI_MODEL, "rub": {"d1": True}})
    check(fig.rotor_counts == {"shafts": 2, "elements": 10, "nodes": 12, "disks": 2,
                               "bearings": 4, "stators": 1}, fig.rotor_counts)
    nodes = [t.get_text() for t in fig.axes[0].texts if t.get_gid() == "node"]
    check("lp.node7" in nodes and "hp.node5" in nodes, nodes)


def test_draw_command_and_drawing():
    work = tempfile.mkdtemp(dir=D.tmp.name)
    out = os.path.join(work, "three.png")
    env = dict(os.environ, PYTHONPATH=CLIENT_PATH, ROTORD_URL="http://127.0.0.1:%d" % D.port)
    p = subprocess.run([sys.executable, "-m", "rotorclient", "draw",
                        os.path.join(ROOT, "examples", "three-disk.json"), "-o", out],
                       capture_output=True, text=True, env=env)
    check(p.returncode == 0 and p.stdout.strip() == out, p.stderr)
    check(png_size(out)[0] > 800)
    # the drawing was made from the merged model (the patch has no E)
    check("E = 2.07e+11 Pa" in subprocess.run(
        [sys.executable, "-c", "import json,sys; from rotorclient import draw, Client; "
         "d = Client().validate(json.load(open(sys.argv[1]))); "
         "print(draw.draw(d).axes[0].get_legend().get_texts()[0].get_text())",
         os.path.join(ROOT, "examples", "three-disk.json")], capture_output=True, text=True,
        env=env).stdout)
    norm = client().validate(json.load(open(os.path.join(ROOT, "examples", "three-disk.json"))))
    fig = draw.draw(norm)
    check(fig.rotor_counts == {"shafts": 1, "elements": 10, "nodes": 11, "disks": 3,
                               "bearings": 2, "stators": 3}, fig.rotor_counts)
    check([p.get_gid() for p in fig.axes[0].patches if (p.get_gid() or "").startswith("disk-")]
          == ["disk-d1", "disk-d2", "disk-d3"])
    # the disk sits at its node: d2 on node 6, z = 5 x 0.06 m
    d2 = by_gid(fig, "disk-d2")[0]
    check(abs(d2.get_x() + d2.get_width() / 2 - 0.30) < 1e-12, d2.get_x())
    stators = by_gid(fig, "stator-d1")
    check(len(stators) == 2 and matplotlib.colors.to_hex(stators[0].get_facecolor()) == "#d62728")
    # a model document directly (rotor preset)
    preset = subprocess.run([os.path.join(BUILD, "rotor"), "preset", "paper"],
                            capture_output=True, text=True).stdout
    fig = draw.draw(json.loads(preset))
    check(fig.rotor_counts["disks"] == 2 and fig.rotor_counts["nodes"] == 5)
    try:
        draw.draw({"analysis": "response", "model": {"disks": {}}})
        raise AssertionError("a patch was drawn")
    except ValueError as e:
        check("no complete model" in str(e))


def test_pip_install_in_a_venv():
    """pip install ./clients/python offline (setuptools from the system), in a
    venv that sees Debian's packages; the package and its console script
    work outside the source tree."""
    if subprocess.run([sys.executable, "-c", "import venv, ensurepip"],
                      capture_output=True).returncode != 0:
        print("SKIP pip install: no venv/ensurepip (sudo apt-get install python3-venv)")
        return
    work = tempfile.mkdtemp(dir=D.tmp.name)
    src = os.path.join(work, "src")
    shutil.copytree(CLIENT_PATH, src, ignore=shutil.ignore_patterns("build", "*.egg-info",
                                                                   "__pycache__"))
    venv = os.path.join(work, "venv")
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", venv], check=True)
    py = os.path.join(venv, "bin", "python")
    p = subprocess.run([py, "-m", "pip", "install", "-q", "--no-build-isolation", "--no-index",
                        src], capture_output=True, text=True)
    check(p.returncode == 0, p.stderr[-2000:])
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    p = subprocess.run([py, "-c", "import rotorclient, rotorclient.plot; "
                        "print(rotorclient.__file__, rotorclient.__version__)"],
                       capture_output=True, text=True, cwd=work, env=env)
    check(p.returncode == 0 and p.stdout.startswith(venv), (p.stdout, p.stderr))
    import rotorclient as here
    check(p.stdout.split()[1] == here.__version__, p.stdout)
    p = subprocess.run([os.path.join(venv, "bin", "rotorclient"), "--url",
                        "http://127.0.0.1:%d" % D.port, "preset"], capture_output=True,
                       text=True, cwd=work, env=env)
    check(p.returncode == 0 and "disk1" in json.loads(p.stdout)["disks"], p.stderr)


def test_notebook_executes():
    """clients/python/examples/quickstart.ipynb with Debian's jupyter
    nbconvert against this daemon: no error, the figures as images."""
    nbconvert = shutil.which("jupyter-nbconvert") or shutil.which("jupyter")
    if not nbconvert or subprocess.run(["jupyter", "nbconvert", "--version"],
                                       capture_output=True).returncode != 0:
        print("SKIP NOTEBOOK: jupyter nbconvert is missing "
              "(sudo apt-get install jupyter-nbconvert python3-ipykernel)")
        return
    work = tempfile.mkdtemp(dir=D.tmp.name)
    nb = os.path.join(work, "quickstart.ipynb")
    shutil.copy(os.path.join(CLIENT_PATH, "examples", "quickstart.ipynb"), nb)
    env = dict(os.environ, PYTHONPATH=CLIENT_PATH, ROTORD_URL="http://127.0.0.1:%d" % D.port,
               PYDEVD_DISABLE_FILE_VALIDATION="1")
    p = subprocess.run(["jupyter", "nbconvert", "--to", "notebook", "--execute",
                        "--ExecutePreprocessor.timeout=180", "--output", "executed.ipynb", nb],
                       capture_output=True, text=True, env=env, cwd=work, timeout=400)
    check(p.returncode == 0, p.stderr[-3000:])
    doc = json.load(open(os.path.join(work, "executed.ipynb")))
    outputs = [o for c in doc["cells"] if c["cell_type"] == "code" for o in c.get("outputs", [])]
    check(not [o for o in outputs if o["output_type"] == "error"], "a cell raised")
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    check(len(images) == 4, len(images))   # orbit, spectrum, bifurcation, model: once each
    text = "".join("".join(o.get("text", "")) for o in outputs)
    check("2 of 11 points failed" in text and "healthy: True" in text, text[:500])
    for ext in ("png", "pdf", "svg"):
        check(os.path.getsize(os.path.join(work, "notebook-out", "orbit." + ext)) > 1000)
    print("notebook executed: %d cells, %d figures" % (len(doc["cells"]), len(images)))


if __name__ == "__main__":
    sys.exit(run_with_daemon([test_numpy_arrays_and_nan, test_to_dataframe_equals_the_daemons_csv,
                              test_unbalance_response_table,
                              test_figures_returned_and_saved_as_png_pdf_svg, test_backend_rule,
                              test_orbit_clearance_circles, test_spectrum_axis_and_log,
                              test_titles_state_the_conditions, test_waterfall_is_a_heat_map,
                              test_regime_map_heat_map_png_and_pdf,
                              test_failed_points_marked_counted_and_explained,
                              test_campbell_damping_ratio_and_lines, test_mode_shapes_plot,
                              test_critical_speed_map_plot, test_frequency_response_plot,
                              test_unbalance_bode_plot_png_and_pdf, test_several_shafts_documents,
                              test_draw_command_and_drawing, test_pip_install_in_a_venv,
                              test_notebook_executes], D))
