"""Batch runs: many requests through one rotord, one result file each.

The requests come from a JSON Lines file (one request document per line) or
from a parameter grid over a base request::

    grid(base, ["attitude=pitch,yaw,roll", "G=2.5,5", "rub=on,off"])

gives the 12 combinations.  ``run_batch`` submits them with at most
``concurrency`` jobs in flight, waits for each, writes
``OUT/<name>.json`` per request and ``OUT/summary.csv``.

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

from .client import Backoff
from .errors import ConnectionFailed, QueueFull, RotordError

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


def set_path(doc, path, value):
    """Sets a dotted path (``solver.steps_per_rev``) in a request.  ``rub``
    given a boolean sets every disk's flag (the keys of the request's
    ``rub``, else disk1 and disk2 of the paper model)."""
    if path == "rub" and isinstance(value, bool):
        disks = sorted(doc.get("rub") or {}) or ["disk1", "disk2"]
        doc["rub"] = {d: value for d in disks}
        return
    keys = path.split(".")
    node = doc
    for k in keys[:-1]:
        node = node.setdefault(k, {})
        if not isinstance(node, dict):
            raise ValueError("%s: %s is not an object in the base request" % (path, k))
    node[keys[-1]] = value


def grid(base, specs):
    """The requests of a parameter grid: ``specs`` are ``key=v1,v2,...``
    strings; returns a list of (name, request, {key: text value})."""
    axes = []
    for spec in specs:
        key, sep, values = spec.partition("=")
        if not sep or not key or not values:
            raise ValueError("grid axis %r: want KEY=V1,V2,..." % spec)
        axes.append((key, values.split(",")))
    out = []
    for combo in itertools.product(*[[(k, v) for v in vs] for k, vs in axes]):
        req = copy.deepcopy(base)
        for key, text in combo:
            set_path(req, key, parse_value(text))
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
    """A few numbers of a result for the summary CSV."""
    row = {}
    orbit = result.get("orbit") or []
    if orbit:
        row["p2p_x_m"] = orbit[0]["stats"]["x"]["p2p"]
        row["p2p_y_m"] = orbit[0]["stats"]["y"]["p2p"]
    spectrum = result.get("spectrum") or []
    if spectrum and spectrum[0].get("peaks_y"):
        row["peak_order_y"] = spectrum[0]["peaks_y"][0]["order"]
    bif = result.get("bifurcation")
    if bif:
        regimes = sorted(set(bif.get("regime", [])))
        row["regimes"] = " ".join(regimes)
    camp = result.get("campbell")
    if camp:
        row["critical_speeds"] = " ".join("%.1f" % s for s in camp.get("critical_speeds", []))
    row["wall_s"] = (result.get("stats") or {}).get("wall_s")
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
    row.update(params)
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
            err = job.get("error") or {}
            row["error"] = err.get("detail") or err.get("title") or job["status"]
    except (RotordError, TimeoutError) as e:
        row.setdefault("status", "error")
        row["error"] = str(e).splitlines()[0]
    return row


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
    numbers after, in first-seen order."""
    fixed = ["name", "status", "job_id", "cached", "file", "error"]
    extra = []
    for r in rows:
        for k in r:
            if k not in fixed and k not in extra:
                extra.append(k)
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=fixed + extra)
        w.writeheader()
        for r in rows:
            w.writerow(r)

