"""Batch runs: many requests through one rotord, one result file each.

The requests come from a JSON Lines file (one request document per line) or
from a parameter grid over a base request::

    grid(base, ["attitude=pitch,yaw,roll", "G=2.5,5", "rub=on,off"])

gives the 12 combinations.  Any dotted request path is an axis, model
paths included (``model.disks.d3.rub.mu=0.01,0.02``,
``model.shaft.elements.2.L=0.05,0.06``: an array element is taken from
the merged model first, since a merge patch replaces arrays whole).
``rub=on,off`` switches every disk of the request's OWN model (its merged
model's disks, asked of the daemon's POST /v1/validate), ``rub=d1+d3``
only those.  ``run_batch`` submits them with at most ``concurrency`` jobs
in flight, waits for each, writes ``OUT/<name>.json`` per request and
``OUT/summary.csv`` (LF line ends, units in the header, the regime, rub
contact fraction and peak force, and for a failed job its problem's cause
and JSON pointers).

It survives a daemon restart: connection failures and 429/503 answers are
retried with backoff for up to ``retry_for`` seconds; each submission
carries an Idempotency-Key derived from the request, so a retried POST
finds its job, and waits resume on already submitted jobs (they are
durable).  A result file already present is kept and not run again, so
running the same batch twice only does what is missing.
"""
import concurrent.futures
import copy
import csv
import hashlib
import itertools
import json
import os
import sys
import threading
import time

from . import regime as regime_mod
from .client import Backoff
from .errors import BadRequest, ConnectionFailed, QueueFull, RotordError
from .result import param_unit, with_unit

ON = ("on", "true", "yes")
OFF = ("off", "false", "no")


def parse_value(text):
    """A grid value: on/off/true/false as booleans, numbers as numbers, JSON
    (e.g. ``[1,2]``) as JSON, anything else as the string."""
    low = text.lower()
    if low in ON:
        return True
    if low in OFF:
        return False
    try:
        return json.loads(text)
    except ValueError:
        return text


class ModelInfo:
    """What a grid needs to know of a request's merged model, asked of the
    daemon once per distinct request (POST /v1/validate, retried while the
    daemon is unreachable): its disks and the normalised request."""

    def __init__(self, client, retry_for=300.0):
        self.client, self.retry_for = client, retry_for
        self.cache = {}
        self.lock = threading.Lock()

    def normalised(self, request):
        key = json.dumps(request, sort_keys=True)
        with self.lock:
            if key in self.cache:
                return self.cache[key]
        try:
            doc = retrying(lambda: self.client.validate(request), self.retry_for)
        except BadRequest:
            doc = None   # the submission reports the request's own errors
        with self.lock:
            self.cache[key] = doc
        return doc

    def disks(self, request):
        doc = self.normalised(request)
        if doc is None:
            return None
        disks = (doc.get("model") or {}).get("disks") or {}
        return sorted(k for k, v in disks.items() if isinstance(v, dict)) or \
            sorted(doc.get("rub") or {})


def offline_disks(request):
    """The disks a request names itself (its rub flags), when there is no
    daemon to ask; None when it names none."""
    return sorted(request.get("rub") or {}) or None


def set_rub(doc, value, disks):
    """rub on/off for every disk, or on for the disks named ``d1+d3`` and
    off for the others."""
    if disks is None:
        raise ValueError("rub=%s: the model's disks are not known (no daemon to ask, and the "
                         "base request has no rub flags)" % value)
    if isinstance(value, bool):
        doc["rub"] = {d: value for d in disks}
        return
    on = [d for d in str(value).split("+") if d]
    unknown = sorted(set(on) - set(disks))
    if unknown:
        raise ValueError("rub=%s: no disk %s in the model (disks: %s)"
                         % (value, ", ".join(unknown), ", ".join(disks)))
    doc["rub"] = {d: d in on for d in disks}


def set_path(doc, path, value, normalised=None):
    """Sets a dotted path (``solver.steps_per_rev``, ``model.disks.d3.rub.mu``)
    in a request.  A numeric segment indexes an array
    (``model.shaft.elements.2.L``); when the request does not hold that
    array itself it is copied from the merged model (``normalised``: a
    function giving the normalised request of doc) and then changed."""
    keys = path.split(".")
    node = doc
    for depth, k in enumerate(keys[:-1]):
        nxt = keys[depth + 1]
        if isinstance(node, list):
            node = node[int(k)]
            continue
        child = node.get(k)
        if nxt.isdigit() and not isinstance(child, list):
            full = normalised(doc) if normalised else None
            for kk in keys[:depth + 1]:
                full = full.get(kk) if isinstance(full, dict) else None
            if not isinstance(full, list):
                raise ValueError("%s: %s is not an array of the merged model"
                                 % (path, ".".join(keys[:depth + 1])))
            child = node[k] = copy.deepcopy(full)
        elif child is None:
            child = node[k] = {}
        node = child
        if not isinstance(node, (dict, list)):
            raise ValueError("%s: %s is not an object in the base request" % (path, k))
    last = keys[-1]
    if isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value


def grid(base, specs, info=None):
    """The requests of a parameter grid: ``specs`` are ``key=v1,v2,...``
    strings; returns a list of (name, request, {key: text value}).  info
    (a ModelInfo) resolves ``rub`` to the model's own disks and array
    paths; without it, rub needs the base request's rub flags."""
    axes = []
    for spec in specs:
        key, sep, values = spec.partition("=")
        if not sep or not key or not values:
            raise ValueError("grid axis %r: want KEY=V1,V2,..." % spec)
        axes.append((key, values.split(",")))
    out = []
    for combo in itertools.product(*[[(k, v) for v in vs] for k, vs in axes]):
        req = copy.deepcopy(base)
        rub = None
        for key, text in combo:
            if key == "rub":
                rub = parse_value(text)
            else:
                set_path(req, key, parse_value(text), info.normalised if info else None)
        if rub is not None:   # last: the other axes may change the model's disks
            disks = info.disks(dict(req, rub={})) if info else None
            set_rub(req, rub, disks if disks is not None else offline_disks(req))
        name = "_".join("%s=%s" % (k, v) for k, v in combo) or "base"
        out.append((safe_name(name), req, dict(combo)))
    return out


def read_jsonl(path):
    """The requests of a JSON Lines file (blank lines and # comments skipped)
    as (name, request, {}) with names 0001, 0002, ... by line order."""
    out = []
    with open(path, encoding="utf-8") as f:
        for lineno, line in enumerate(f, 1):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            try:
                req = json.loads(line)
            except ValueError as e:
                raise ValueError("%s:%d: %s" % (path, lineno, e)) from None
            if not isinstance(req, dict):
                raise ValueError("%s:%d: a request must be a JSON object" % (path, lineno))
            out.append(("%04d" % (len(out) + 1), req, {}))
    return out


def safe_name(text):
    """A file name from a label: keeps letters, digits and ``=.,-_+``."""
    return "".join(c if c.isalnum() or c in "=.,-_+" else "-" for c in text)[:150]


def idempotency_key(request):
    """The same key for the same request document, whatever its key order."""
    canon = json.dumps(request, sort_keys=True, separators=(",", ":"))
    return "batch-" + hashlib.sha256(canon.encode()).hexdigest()[:40]


def retrying(fn, retry_for):
    """Calls fn() until it does not raise ConnectionFailed or QueueFull, with
    backoff honouring Retry-After, for at most retry_for seconds."""
    end = time.monotonic() + retry_for
    backoff = Backoff()
    while True:
        try:
            return fn()
        except (ConnectionFailed, QueueFull) as e:
            if time.monotonic() >= end:
                raise
            time.sleep(min(backoff.delay(getattr(e, "retry_after", 0.0)),
                           max(0.0, end - time.monotonic())))


def summarise(result):
    """The numbers of a result for the summary CSV, headers with units:
    the first output node's peak-to-peak and first spectral peak, the
    regime (the result's own label; for a response, the label of its
    Poincare samples by core's rule, rotorclient.regime), each rubbing
    disk's contact fraction and peak normal force, and for sweeps the
    regimes, failed points and critical speeds; for an unbalance response
    the first node's largest semi-major axis and its speed, and its
    resonance peaks' speeds and amplification factors ("-" where a
    half-power speed is outside the sweep); for a Campbell diagram the
    critical speeds and their modes' logarithmic decrements; for a critical
    speed map the speeds where each mode meets the bearings' own stiffness
    (low-high over the bearings and directions)."""
    row = {}
    orbit = result.get("orbit") or []
    if orbit:
        o = orbit[0]
        row["node"] = o["node"]
        row["p2p_x [m]"] = o["stats"]["x"]["p2p"]
        row["p2p_y [m]"] = o["stats"]["y"]["p2p"]
    spectrum = result.get("spectrum") or []
    if spectrum and spectrum[0].get("peaks_y"):
        row["peak_order_y"] = spectrum[0]["peaks_y"][0]["order"]
        row["peak_amp_y [m]"] = spectrum[0]["peaks_y"][0]["amp"]
    poincare = result.get("poincare") or []
    if poincare and orbit:
        label = result.get("regime") or regime_mod.classify(
            poincare[0]["y"], orbit[0]["stats"]["y"]["p2p"])
        row["regime"], row["period"] = (label, "") if isinstance(label, str) else label
    rub = result.get("rub")
    if isinstance(rub, dict):
        for disk, r in sorted(rub.items()):
            row["%s contact_fraction" % disk] = r.get("contact_fraction")
            row["%s max_normal_force [N]" % disk] = r.get("max_normal_force")
        if rub:
            row["contact_fraction_max"] = max(r.get("contact_fraction", 0) for r in rub.values())
            row["max_normal_force_max [N]"] = max(r.get("max_normal_force", 0)
                                                  for r in rub.values())
    bearings = result.get("bearings")   # a response's dynamic bearing loads
    if isinstance(bearings, dict):
        for name, b in sorted(bearings.items()):
            row["%s max_load [N]" % name] = b.get("max")
    sweep = (result.get("bifurcation") or result.get("waterfall") or result.get("campbell") or
             result.get("unbalance_response") or result.get("critical_speed_map") or
             result.get("frequency_response"))
    bif = result.get("bifurcation")
    if bif:
        counts = {}
        for reg in bif.get("regime", []):
            counts[reg] = counts.get(reg, 0) + 1
        row["regime"] = " ".join("%s:%d" % kv for kv in sorted(counts.items()))
    if isinstance(sweep, dict):
        n = len(sweep.get("values") or sweep.get("stiffness") or sweep.get("speeds") or
                sweep.get("frequencies") or [])
        row["failed_points"] = "%d of %d" % (len(sweep.get("failures") or []), n)
    rmap = result.get("regime_map")
    if isinstance(rmap, dict):   # its cells
        n = (len((rmap.get("x") or {}).get("values") or []) *
             len((rmap.get("y") or {}).get("values") or []))
        row["failed_points"] = "%d of %d" % (len(rmap.get("failures") or []), n)
    camp = result.get("campbell")
    if camp:
        row["critical_speeds [rad/s]"] = " ".join("%.1f" % s
                                                  for s in camp.get("critical_speeds", []))
        # their modes' logarithmic decrements, in the same order
        fw = sorted((x for x in camp.get("crossings") or [] if x.get("whirl") == "forward"),
                    key=lambda x: x["speed"])
        row["critical_log_decs"] = " ".join("-" if x.get("log_dec") is None else
                                            "%.3f" % x["log_dec"] for x in fw)
        # where the linearised rotor loses its stability (the lowest onset)
        onsets = [x["speed"] for x in camp.get("stability_thresholds") or [] if x.get("onset")]
        row["instability_onset [rad/s]"] = "%.1f" % min(onsets) if onsets else ""
    cmap = result.get("critical_speed_map")
    if isinstance(cmap, dict):   # where each mode meets the bearings' own stiffness
        by_mode = {}
        for x in cmap.get("intersections") or []:
            by_mode.setdefault(x["mode"], []).append(x["speed"])
        row["bearing_critical_speeds [rad/s]"] = " ".join(
            "%.1f" % min(v) if max(v) - min(v) < 0.05 else "%.1f-%.1f" % (min(v), max(v))
            for _, v in sorted(by_mode.items()))
    unb = result.get("unbalance_response")
    if isinstance(unb, dict) and unb.get("lines") and unb["lines"][0].get("nodes"):
        e = unb["lines"][0]["nodes"][0]
        peak = max(((m, s) for m, s in zip(e.get("major") or [], unb.get("speeds") or [])
                    if m is not None), default=None)
        if peak:
            row["node"] = e.get("node")
            row["major_max [m]"], row["major_max_speed [rad/s]"] = peak
        peaks = e.get("peaks") or []
        if peaks:   # its resonances, with API 684's amplification factors
            row["peak_speeds [rad/s]"] = " ".join("%.1f" % p["speed"] for p in peaks)
            row["amplification_factors"] = " ".join(
                "-" if p.get("amplification_factor") is None else
                "%.2f" % p["amplification_factor"] for p in peaks)
            if "separation_margin" in peaks[0]:   # with output.operating_speeds (API 617)
                row["separation_margins [%]"] = " ".join("%.1f" % p["separation_margin"]
                                                         for p in peaks)
                row["meets_separation_margins"] = " ".join(
                    {True: "yes", False: "no"}.get(p.get("meets_separation_margin"), "-")
                    for p in peaks)
    frf = result.get("frequency_response")
    if isinstance(frf, dict) and frf.get("nodes"):
        e = frf["nodes"][0]   # the first node's receptance peaks, x then y, with their Q
        row["node"] = e.get("node")
        for c in ("x", "y"):
            peaks = e.get(c + "_peaks") or []
            if peaks:
                row["%s_peak_frequencies [rad/s]" % c] = " ".join("%.1f" % p["frequency"]
                                                                  for p in peaks)
                row["%s_q_factors" % c] = " ".join(
                    "-" if p.get("amplification_factor") is None else
                    "%.2f" % p["amplification_factor"] for p in peaks)
    row["wall [s]"] = (result.get("stats") or {}).get("wall_s")
    return row


def problem_columns(problem):
    """The summary columns of a failed job's problem document: detail,
    cause (run-failed), and the JSON pointers of a 400's errors."""
    problem = problem or {}
    row = {"error": problem.get("detail") or problem.get("title") or ""}
    if problem.get("cause"):
        row["error_cause"] = problem["cause"]
        if problem.get("t") is not None:
            row["error_t [s]"] = problem["t"]
    errors = problem.get("errors") or []
    if errors:
        row["error_pointers"] = " ".join(e.get("pointer") or "(document)" for e in errors)
        row["error"] = "; ".join("%s: %s" % (e.get("pointer") or "(document)", e.get("message"))
                                 for e in errors)
    return row


class Progress:
    """A progress bar on a terminal (one line, redrawn), else one log line
    per finished request; on ``stream`` (stderr)."""

    def __init__(self, total, stream=None):
        self.total, self.done, self.failed = total, 0, 0
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.lock = threading.Lock()
        self.t0 = time.monotonic()

    def finished(self, name, status):
        with self.lock:
            self.done += 1
            if status != "successful":
                self.failed += 1
            if self.tty:
                width = 30
                filled = int(width * self.done / max(1, self.total))
                self.stream.write("\r[%s%s] %d/%d done, %d failed, %.0f s " % (
                    "#" * filled, "." * (width - filled), self.done, self.total,
                    self.failed, time.monotonic() - self.t0))
                if self.done == self.total:
                    self.stream.write("\n")
            else:
                self.stream.write("%d/%d %s %s\n" % (self.done, self.total, name, status))
            self.stream.flush()


def run_one(client, item, out_dir, retry_for, timeout):
    """Submits, waits for and stores one request; returns its summary row."""
    name, req, params = item
    path = os.path.join(out_dir, name + ".json")
    row = {"name": name}
    row.update(param_columns(params))
    if os.path.exists(path):
        with open(path, encoding="utf-8") as f:
            result = json.load(f)
        row.update(status="successful", job_id="", cached="file", file=path)
        row.update(summarise(result))
        return row
    key = idempotency_key(req)
    try:
        job = retrying(lambda: client.submit(req, idempotency_key=key), retry_for)
        row["job_id"] = job["id"]
        row["cached"] = bool(job.get("cached"))
        if job.get("status") not in ("successful", "failed", "dismissed"):
            job = client.wait(job["id"], timeout=timeout, retry_for=retry_for)
        row["status"] = job["status"]
        if job["status"] == "successful":
            result = retrying(lambda: client.result(job["id"]), retry_for)
            tmp = path + ".tmp"
            with open(tmp, "w", encoding="utf-8") as f:
                json.dump(result, f)
            os.replace(tmp, path)
            row["file"] = path
            row.update(summarise(result))
        else:
            row.update(problem_columns(job.get("error") or {"detail": job["status"]}))
    except BadRequest as e:
        row["status"] = "invalid"
        row.update(problem_columns(e.problem))
    except (RotordError, TimeoutError) as e:
        row.setdefault("status", "error")
        row.update(problem_columns(getattr(e, "problem", None)))
        row["error"] = row.get("error") or str(e).splitlines()[0]
    return row


def param_columns(params):
    """Grid parameters as summary columns, named with their units
    (``speed [rad/s]``, ``model.disks.d3.rub.delta [m]``)."""
    return {with_unit(k, "" if k in ("rub", "attitude") else param_unit(k)): v
            for k, v in params.items()}


def run_batch(client, items, out_dir, concurrency=4, retry_for=300.0, timeout=None,
              progress=None):
    """Runs every (name, request, params) item; writes the result files and
    OUT/summary.csv; returns the summary rows in item order."""
    os.makedirs(out_dir, exist_ok=True)
    progress = progress or Progress(len(items))
    rows = [None] * len(items)
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, concurrency)) as pool:
        futures = {pool.submit(run_one, client, it, out_dir, retry_for, timeout): i
                   for i, it in enumerate(items)}
        for fut in concurrent.futures.as_completed(futures):
            i = futures[fut]
            rows[i] = fut.result()
            progress.finished(rows[i]["name"], rows[i].get("status"))
    write_summary(os.path.join(out_dir, "summary.csv"), rows)
    return rows


def write_summary(path, rows):
    """The summary CSV: fixed columns first, grid parameters and result
    numbers after, in first-seen order; LF line ends."""
    fixed = ["name", "status", "job_id", "cached", "file", "error", "error_cause",
             "error_pointers"]
    extra = []
    for r in rows:
        for k in r:
            if k not in fixed and k not in extra:
                extra.append(k)
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=fixed + extra, lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow(r)

