"""python3 -m rotorclient: rotord from the shell.

    python3 -m rotorclient submit REQ.json [--wait] [-o RESULT.json]
    python3 -m rotorclient status ID | wait ID | cancel ID   (ID: a unique prefix of 4+ hex digits)
    python3 -m rotorclient result ID [-o F] [--csv [--table T]]
    python3 -m rotorclient list [--status S] [--analysis A] [--tag T] [--name N] [--limit N]
    python3 -m rotorclient events ID | validate REQ.json | preset [NAME] | presets
    python3 -m rotorclient batch (--jsonl F | --grid K=V1,V2 ...) [--base REQ] -o DIR
    python3 -m rotorclient plot RESULT.json|ID... [-o DIR] [--kind orbit,spectrum,...]
                             [--format png,pdf,svg] [--dpi N] [--log] [--lines 0.5,1,2]
    python3 -m rotorclient draw REQ_OR_MODEL.json [-o rotor.png]

ID may be any unique prefix of a job id (at least 4 hex digits, as the
dashboard shows 8); an ambiguous one is an error naming the matches.
The daemon is --url (default $ROTORD_URL or http://127.0.0.1:8080), the
token --token (default $ROTORD_TOKEN).  REQ may be "-" for stdin.  Exit
status: 0 ok, 1 failed job or error, 2 invalid request or usage, 3
matplotlib missing.
"""
import argparse
import json
import os
import sys

from . import batch as batch_mod
from .client import DEFAULT_URL, Client
from .errors import BadRequest, ConnectionFailed, RotordError
from .result import TABLES


def read_json(path):
    """A JSON document from a file, or stdin for "-"."""
    if path == "-":
        return json.load(sys.stdin)
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def emit(doc, out=None):
    """Writes a JSON document to the file out, or pretty to stdout."""
    if out:
        with open(out, "w", encoding="utf-8") as f:
            json.dump(doc, f)
    else:
        json.dump(doc, sys.stdout, indent=2)
        sys.stdout.write("\n")


def show_progress(job):
    """Progress on stderr while waiting, redrawn on a terminal."""
    if sys.stderr.isatty():
        sys.stderr.write("\r%s %s %3d%% " % (job["id"][:8], job["status"], job.get("progress", 0)))
        if job["status"] in ("successful", "failed", "dismissed"):
            sys.stderr.write("\n")
        sys.stderr.flush()


def wait_and_report(c, job_id, timeout):
    job = c.wait(job_id, timeout=timeout, on_update=show_progress)
    if job["status"] != "successful":
        emit(job)
        return None
    return job


def cmd_submit(c, a):
    job = c.submit(read_json(a.request), idempotency_key=a.idempotency_key)
    if not a.wait:
        emit(job)
        return 0
    if job["status"] != "successful" and wait_and_report(c, job["id"], a.timeout) is None:
        return 1
    emit(c.result(job["id"]), a.output)
    return 0


def cmd_status(c, a):
    emit(c.status(c.resolve_id(a.id)))
    return 0


def cmd_wait(c, a):
    job = c.wait(c.resolve_id(a.id), timeout=a.timeout, on_update=show_progress)
    emit(job)
    return 0 if job["status"] == "successful" else 1


def cmd_result(c, a):
    if a.table and not a.csv:
        print("result: --table needs --csv", file=sys.stderr)
        return 2
    if a.csv:
        text = c.result_csv(c.resolve_id(a.id), a.table)
        if a.output:
            with open(a.output, "w", encoding="utf-8", newline="") as f:
                f.write(text)
        else:
            sys.stdout.write(text)
        return 0
    emit(c.result(c.resolve_id(a.id)), a.output)
    return 0


def cmd_cancel(c, a):
    emit(c.cancel(c.resolve_id(a.id)))
    return 0


def cmd_list(c, a):
    emit(c.list(status=a.status, limit=a.limit, after=a.after, analysis=a.analysis, tag=a.tag,
                name=a.name))
    return 0


def cmd_events(c, a):
    for ev in c.events(c.resolve_id(a.id)):
        print("%s %s" % (ev.event, json.dumps(ev.data)), flush=True)
    return 0


def cmd_validate(c, a):
    emit(c.validate(read_json(a.request)))
    return 0


def cmd_preset(c, a):
    emit(c.preset(a.name))
    return 0


def cmd_presets(c, a):
    emit(c.presets())
    return 0


def looks_like_file(source):
    return source.endswith(".json") or os.sep in source or source.startswith(".")


def load_source(c, source):
    """A result from a file, or fetched by job id; a missing file is named as
    one (not looked up as a job)."""
    if os.path.exists(source):
        return read_json(source), os.path.splitext(os.path.basename(source))[0]
    if looks_like_file(source):
        raise ValueError("%s: no such file" % source)
    return c.result(c.resolve_id(source)), source[:8]


def cmd_batch(c, a):
    if bool(a.jsonl) == bool(a.grid):
        raise SystemExit("batch: give either --jsonl FILE or --grid KEY=V1,V2 ...")
    if a.jsonl:
        items = batch_mod.read_jsonl(a.jsonl)
    else:
        base = json.loads(a.base) if a.base.lstrip().startswith("{") else read_json(a.base)
        items = batch_mod.grid(base, a.grid, batch_mod.ModelInfo(c, a.retry_for))
    rows = batch_mod.run_batch(c, items, a.output, concurrency=a.concurrency,
                               retry_for=a.retry_for, timeout=a.timeout)
    bad = [r for r in rows if r.get("status") != "successful"]
    print("%d requests: %d successful, %d not; results and summary.csv in %s"
          % (len(rows), len(rows) - len(bad), len(bad), a.output), file=sys.stderr)
    for r in bad:
        print("  %s: %s %s" % (r["name"], r.get("status"), r.get("error", "")), file=sys.stderr)
    return 1 if bad else 0


def cmd_plot(c, a):
    from . import plot
    from .result import Result, failure_text
    kinds = [k for k in (a.kind or "").split(",") if k]
    formats = [f for f in a.format.split(",") if f]
    lines = [float(x) for x in a.lines.split(",") if x] if a.lines else None
    for source in a.sources:
        result, stem = load_source(c, source)
        try:
            paths = plot.plot_result(result, a.output, stem, kinds, formats=formats, dpi=a.dpi,
                                     log=a.log or None, max_order=a.max_order, lines=lines)
        except plot.MatplotlibMissing as e:
            print(e, file=sys.stderr)
            return 3
        except ValueError as e:
            raise ValueError("%s: %s" % (source, e)) from None
        for p in paths:
            print(p)
        r = Result(result)
        if r.failures:
            mp = r.map_params
            print("%s: %d of %d %s failed:" % (source, len(r.failures), r.point_count,
                                              "map cells" if mp else "sweep points"),
                  file=sys.stderr)
            for f in r.failures:
                print("  " + failure_text(f, *(mp or (r.param,))), file=sys.stderr)
    return 0


def cmd_draw(c, a):
    from . import draw, plot
    from . import model as model_mod
    if not os.path.exists(a.source):
        raise ValueError("%s: no such file" % a.source)
    doc = read_json(a.source)
    m = model_mod.model_of(doc)
    if "analysis" in doc and "schema" not in doc:
        # a request's model patches its preset: the daemon merges it
        try:
            doc = c.validate(doc)
        except ConnectionFailed:
            if not model_mod.is_complete(m or {}):
                raise
            print("rotorclient: %s unreachable, drawing the request's own model" % c.base_url,
                  file=sys.stderr)
    elif m is None:
        raise ValueError("%s: not a model, request or result document" % a.source)
    out = a.output or os.path.splitext(os.path.basename(a.source))[0] + "-model.png"
    try:
        fig = draw.draw(doc)
    except plot.MatplotlibMissing as e:
        print(e, file=sys.stderr)
        return 3
    plot.save(fig, out, dpi=a.dpi)
    print(out)
    return 0


def parser():
    p = argparse.ArgumentParser(prog="python3 -m rotorclient",
                                description="Client of rotord, the rotor dynamics service.")
    p.add_argument("--url", default=os.environ.get("ROTORD_URL") or DEFAULT_URL,
                   help="daemon URL (default $ROTORD_URL or %(default)s)")
    p.add_argument("--token", default=None, help="bearer token (default $ROTORD_TOKEN)")
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("submit", help="submit a request document")
    s.add_argument("request", help="request JSON file, - for stdin")
    s.add_argument("--wait", action="store_true", help="wait and print the result")
    s.add_argument("-o", "--output", help="with --wait: write the result here")
    s.add_argument("--timeout", type=float, help="with --wait: give up after S seconds")
    s.add_argument("--idempotency-key", help="same key, same job on a retry")
    s.set_defaults(fn=cmd_submit)

    for name, fn, text in (("status", cmd_status, "job status"),
                           ("result", cmd_result, "result document"),
                           ("cancel", cmd_cancel, "cancel or forget a job"),
                           ("events", cmd_events, "follow the job's events (SSE)"),
                           ("wait", cmd_wait, "wait until the job ends")):
        s = sub.add_parser(name, help=text)
        s.add_argument("id")
        if name == "result":
            s.add_argument("-o", "--output", help="write to this file")
            s.add_argument("--csv", action="store_true",
                           help="one table as CSV (GET ...?format=csv)")
            s.add_argument("--table", help="with --csv: " + ", ".join(TABLES))
        if name == "wait":
            s.add_argument("--timeout", type=float, help="give up after S seconds")
        s.set_defaults(fn=fn)

    s = sub.add_parser("list", help="list jobs, newest first")
    s.add_argument("--status")
    s.add_argument("--limit", type=int)
    s.add_argument("--after", help="the 'next' cursor of the previous page")
    s.add_argument("--analysis", help="response, bifurcation, waterfall, campbell, regime_map, "
                                      "periodic, continuation, unbalance_response, "
                                      "critical_speed_map or frequency_response")
    s.add_argument("--tag", help="jobs whose request has this tag")
    s.add_argument("--name", help="jobs whose request has this name")
    s.set_defaults(fn=cmd_list)

    s = sub.add_parser("validate", help="print the normalised request")
    s.add_argument("request")
    s.set_defaults(fn=cmd_validate)

    s = sub.add_parser("preset", help="print a preset model")
    s.add_argument("name", nargs="?", default="paper")
    s.set_defaults(fn=cmd_preset)

    s = sub.add_parser("presets", help="list the daemon's presets")
    s.set_defaults(fn=cmd_presets)

    s = sub.add_parser("batch", help="run many requests, one result file each")
    s.add_argument("--jsonl", help="JSON Lines file, one request per line")
    s.add_argument("--grid", nargs="+", metavar="KEY=V1,V2",
                   help="parameter grid, e.g. attitude=pitch,yaw G=2.5,5 rub=on,off")
    s.add_argument("--base", default='{"analysis":"response"}',
                   help="base request of the grid: a file or inline JSON (default %(default)s)")
    s.add_argument("-o", "--output", default="batch-out", help="directory (default %(default)s)")
    s.add_argument("-j", "--concurrency", type=int, default=4,
                   help="jobs in flight (default %(default)s)")
    s.add_argument("--retry-for", type=float, default=300,
                   help="keep retrying an unreachable daemon this long (default %(default)s s)")
    s.add_argument("--timeout", type=float, help="per job: give up after S seconds")
    s.set_defaults(fn=cmd_batch)

    s = sub.add_parser("plot", help="plots of a result (needs matplotlib)")
    s.add_argument("sources", nargs="+", metavar="RESULT",
                   help="result JSON file, or a job id to fetch; several allowed")
    s.add_argument("-o", "--output", default=".", help="directory (default: here)")
    s.add_argument("--kind", help="comma list of orbit,spectrum,bifurcation,waterfall,campbell,"
                                  "mode_shapes,"
                                  "regime_map,unbalance_response,critical_speed_map,"
                                  "frequency_response,continuation,periodic,stability")
    s.add_argument("--format", default="png", help="comma list of png,pdf,svg (default png)")
    s.add_argument("--dpi", type=int, default=150, help="PNG resolution (default %(default)s)")
    s.add_argument("--log", action="store_true",
                   help="logarithmic amplitude (spectrum, waterfall)")
    s.add_argument("--max-order", type=float, help="spectrum: end the order axis here")
    s.add_argument("--lines", help="campbell: excitation lines, e.g. 0.5,1,2 (default 1)")
    s.set_defaults(fn=cmd_plot)

    s = sub.add_parser("draw", help="a drawing of the model (needs matplotlib)")
    s.add_argument("source", metavar="REQ_OR_MODEL",
                   help="model, request (a patch is merged by the daemon) or result JSON")
    s.add_argument("-o", "--output", help="PNG, PDF or SVG file (default STEM-model.png)")
    s.add_argument("--dpi", type=int, default=150)
    s.set_defaults(fn=cmd_draw)
    return p


def main(argv=None):
    a = parser().parse_args(argv)
    c = Client(a.url, token=a.token)
    try:
        return a.fn(c, a)
    except BadRequest as e:
        print("rotorclient: %s" % e, file=sys.stderr)
        return 2
    except (RotordError, TimeoutError, ValueError, OSError) as e:
        print("rotorclient: %s" % e, file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
