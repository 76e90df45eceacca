"""Stdlib-only helpers for rotord's end-to-end tests (tests/e2e/test_server*.py).

Daemon starts rotord (or rotord-fake) on a free loopback port (--listen
127.0.0.1:0; the port is read from the "listening on" log line) with a
temporary data directory; http() talks to it; run() executes the test
functions and prints "N passed, N failed" last; run_with_daemon() is the
main() of a file whose tests share one daemon.  rotor_run() runs
`build/rotor run` on a request; mpi_sanitizer_env() and
write_mpi_leak_suppressions() set up sanitizer builds under Open MPI.
"""
import csv
import http.client
import io
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
import traceback

BUILD = os.environ.get("ROTOR_BUILD") or os.path.join(
    os.path.dirname(os.path.abspath(__file__)), "..", "..", "build")
ROTOR = os.path.join(BUILD, "rotor")


class Daemon:
    def __init__(self, binary, data=None, args=(), token=None, env=None, nofile=None,
                 tokens=None):
        self.binary = binary
        self.tmp = tempfile.TemporaryDirectory(prefix="rotord-test-")
        self.data = data or os.path.join(self.tmp.name, "data")
        self.args = list(args)
        self.token = token
        self.env = env
        self.token_file = None
        self.nofile = nofile   # (soft, hard) RLIMIT_NOFILE for the daemon
        if token is not None or tokens is not None:
            self.token_file = os.path.join(self.tmp.name, "tokens")
            with open(self.token_file, "w") as f:
                # tokens: the file's text as given ("name:token [admin]" lines)
                f.write(tokens if tokens is not None else
                        "# test tokens\nother-token-1234\n%s\n" % token)
        self.proc = None
        self.lines = []
        self.port = None

    def start(self, timeout=10):
        cmd = [self.binary, "--listen", "127.0.0.1:0", "--data", self.data] + self.args
        if self.token_file:
            cmd += ["--token-file", self.token_file]
        env = dict(os.environ)
        env.update(self.env or {})
        self.lines = []
        self.port = None
        preexec = None
        if self.nofile is not None:
            import resource
            limits = self.nofile

            def preexec():
                resource.setrlimit(resource.RLIMIT_NOFILE, limits)
        self.proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                     env=env, preexec_fn=preexec)
        ready = threading.Event()

        def reader(proc, lines):
            for raw in proc.stderr:
                line = raw.decode("utf-8", "replace").rstrip("\n")
                lines.append(line)
                if "listening on http://" in line:
                    self.port = int(line.split("listening on http://")[1].split()[0]
                                    .rsplit(":", 1)[1])
                    ready.set()
            ready.set()

        threading.Thread(target=reader, args=(self.proc, self.lines), daemon=True).start()
        if not ready.wait(timeout) or self.port is None:
            self.kill()
            raise RuntimeError("rotord did not start:\n" + "\n".join(self.lines[-20:]))
        return self

    def http(self, method, path, body=None, headers=None, token="default", timeout=30):
        """Returns (status, headers as a lower-case dict, body bytes)."""
        h = dict(headers or {})
        if token == "default":
            token = self.token
        if token is not None:
            h.setdefault("Authorization", "Bearer " + token)
        if isinstance(body, (dict, list)):
            body = json.dumps(body).encode()
            h.setdefault("Content-Type", "application/json")
        elif isinstance(body, str):
            body = body.encode()
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=timeout)
        try:
            conn.request(method, path, body=body, headers=h)
            r = conn.getresponse()
            data = r.read()
            return r.status, {k.lower(): v for k, v in r.getheaders()}, data
        finally:
            conn.close()

    def json(self, method, path, body=None, headers=None, **kw):
        s, h, b = self.http(method, path, body, headers, **kw)
        return s, h, (json.loads(b) if b else None)

    def submit(self, req, headers=None):
        s, h, doc = self.json("POST", "/v1/jobs", req, headers)
        if s not in (200, 202):
            raise AssertionError("submit: %d %s" % (s, doc))
        return doc

    def wait_status(self, job_id, statuses=("successful", "failed", "dismissed"), timeout=30):
        end = time.time() + timeout
        while time.time() < end:
            s, h, doc = self.json("GET", "/v1/jobs/%s?wait=5" % job_id)
            assert s == 200, (s, doc)
            if doc["status"] in statuses:
                return doc
        raise AssertionError("job %s not %s in %ss" % (job_id, statuses, timeout))

    def wait_for_log(self, text, timeout=10):
        """True once a log line contains text; False if none does within timeout s."""
        t0 = time.time()
        while time.time() - t0 < timeout and not any(text in line for line in self.lines):
            time.sleep(0.02)
        return any(text in line for line in self.lines)

    def wait_workers_idle(self, deadline):
        """True once /metrics reports no busy worker, polled until time.time()
        reaches deadline; False if it still reports one then."""
        m = b""
        while time.time() < deadline:
            s, h, m = self.http("GET", "/metrics")
            if b"rotord_workers_busy 0\n" in m:
                break
            time.sleep(0.05)
        return b"rotord_workers_busy 0\n" in m

    def signal(self, sig):
        self.proc.send_signal(sig)

    def wait_exit(self, timeout=15):
        return self.proc.wait(timeout)

    def kill(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()

    def stop(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(15)
            except subprocess.TimeoutExpired:
                self.kill()

    def close(self):
        self.stop()
        self.tmp.cleanup()
        # sanitizer builds: a report in the daemon's log fails the test
        # (HARNESS_SANITIZER_CHECK=1; make asan runs every script this way)
        if os.environ.get("HARNESS_SANITIZER_CHECK") == "1":
            time.sleep(0.1)
            bad = [l for l in self.lines if "Sanitizer" in l or "runtime error" in l]
            check(not bad, "sanitizer report in the daemon's log: %s" % bad[:5])


def check(cond, msg=""):
    if not cond:
        raise AssertionError(str(msg)[:4000] if not isinstance(msg, str) else msg)


def need_modules(script, *modules):
    """Imports the modules a test file needs beyond the standard library
    (numpy, scipy.integrate, ...).  When one is missing, re-runs the file
    under Debian's /usr/bin/python3, whose python3-* packages the e2e
    runner's python3 may not see; without them there either, prints SKIP
    loudly and exits as a file that ran nothing."""
    import importlib
    try:
        for m in modules:
            importlib.import_module(m)
        return
    except ImportError:
        pass
    if os.path.exists("/usr/bin/python3") and os.path.realpath(sys.executable) != \
            os.path.realpath("/usr/bin/python3"):
        os.execv("/usr/bin/python3", ["/usr/bin/python3"] + sys.argv)
    print("SKIP %s: no %s for %s (sudo apt-get install %s)" % (
        os.path.basename(script), "/".join(modules), sys.executable,
        " ".join("python3-" + m.split(".")[0] for m in modules)))
    print("0 passed, 0 failed")
    sys.exit(0)


def rotor_json(*args, stdin=None, timeout=120):
    """The JSON that `build/rotor ARGS` prints (stdin bytes given), failing
    the test when it fails."""
    p = subprocess.run([ROTOR] + list(args), input=stdin, capture_output=True, timeout=timeout)
    check(p.returncode == 0, p.stderr.decode())
    return json.loads(p.stdout)


def golden_max(f, a, b, rel=1e-11):
    """The maximum of a unimodal f on [a, b] by golden-section search, to rel
    of b."""
    g = (5 ** 0.5 - 1) / 2
    c, d = b - g * (b - a), a + g * (b - a)
    while b - a > rel * b:
        if f(c) > f(d):
            b, d = d, c
            c = b - g * (b - a)
        else:
            a, c = c, d
            d = a + g * (b - a)
    return (a + b) / 2


def check_clean_sigterm_exit(daemon):
    """SIGTERM: the daemon exits 0 within 15 s and its log holds no sanitizer
    report or runtime error."""
    daemon.signal(signal.SIGTERM)
    rc = daemon.wait_exit(15)
    time.sleep(0.1)
    bad = [l for l in daemon.lines if "Sanitizer" in l or "runtime error" in l]
    check(rc == 0 and not bad, (rc, bad[:5]))


def rotor_run(req, timeout=120, command="run"):
    """`build/rotor run FILE` (or another command: validate) with the
    request written to a temporary FILE: (returncode, stdout bytes, stderr
    bytes)."""
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(req, f)
    try:
        p = subprocess.run([ROTOR, command, f.name], capture_output=True, timeout=timeout)
    finally:
        os.unlink(f.name)
    return p.returncode, p.stdout, p.stderr


def rotor_validate(req):
    """`build/rotor validate` on req: (returncode, stdout text, stderr
    text); the stdout is the normalised request, or the problem."""
    rc, out, err = rotor_run(req, 60, "validate")
    return rc, out.decode(), err.decode()


def rotor_result(req, timeout=120):
    """The result document of `build/rotor run` on req; fails the test
    when the run does."""
    rc, out, err = rotor_run(req, timeout)
    check(rc == 0, err.decode())
    return json.loads(out)


def rotor_csv(doc, table):
    """The rows of `build/rotor csv` of result document doc's table (csv
    rows of strings, the header first); fails the test when it fails."""
    with tempfile.TemporaryDirectory() as d:
        src = os.path.join(d, "r.json")
        with open(src, "w") as f:
            json.dump(doc, f)
        p = subprocess.run([ROTOR, "csv", src, "--table", table], capture_output=True,
                           text=True, timeout=60)
    check(p.returncode == 0, p.stderr)
    return list(csv.reader(io.StringIO(p.stdout)))


def write_mpi_leak_suppressions(path):
    """A LeakSanitizer suppressions file for Open MPI's own libraries."""
    with open(path, "w") as f:
        f.write("".join("leak:%s\n" % lib for lib in (
            "libmpi.so", "libopen-pal.so", "libopen-rte.so", "libhwloc.so", "libevent",
            "libpmix.so", "libudev.so")))


def mpi_sanitizer_env(supp):
    """ASAN_OPTIONS and LSAN_OPTIONS (the caller's own, extended) for sanitizer
    builds (make asan) under Open MPI: its allocations live until exit; full
    stacks let LeakSanitizer attribute them to its libraries, suppressed by
    the file supp (write_mpi_leak_suppressions), while leaks of ours still
    fail.  No effect on normal builds."""
    return {
        "ASAN_OPTIONS": ":".join(x for x in (os.environ.get("ASAN_OPTIONS"),
                                             "fast_unwind_on_malloc=0") if x),
        "LSAN_OPTIONS": ":".join(x for x in (os.environ.get("LSAN_OPTIONS"),
                                             "suppressions=" + supp, "print_suppressions=0")
                                 if x)}


class Skip(Exception):
    """Raised by a test that cannot run here (e.g. no permission to mount a
    tmpfs): counted and printed as skipped, never as passed."""


def run(tests, skip_reason=None, only=None):
    """Runs the test functions (those whose names contain one of only, when
    given); prints one line each and the total last."""
    passed = failed = skipped = 0
    if skip_reason:
        print("SKIP: %s" % skip_reason)
        print("0 passed, 0 failed")
        return 0
    for t in tests:
        if only and not any(o in t.__name__ for o in only):
            continue
        t0 = time.time()
        try:
            t()
            passed += 1
            print("PASS %s (%.2f s)" % (t.__name__, time.time() - t0))
        except Skip as e:
            skipped += 1
            print("SKIP %s: %s" % (t.__name__, e))
        except Exception:
            failed += 1
            print("FAIL %s (%.2f s)" % (t.__name__, time.time() - t0))
            traceback.print_exc(file=sys.stdout)
        sys.stdout.flush()
    if skipped:
        print("%d passed, %d failed, %d skipped" % (passed, failed, skipped))
    else:
        print("%d passed, %d failed" % (passed, failed))
    return 1 if failed else 0


def run_with_daemon(tests, daemon, needs=()):
    """The main() of a file whose tests share one daemon (not yet started):
    skips unless daemon.binary and every path in needs is built; else starts
    the daemon, runs the tests named on the command line (all when none are
    named) and closes the daemon."""
    try:
        for p in [daemon.binary] + list(needs):
            if not os.access(p, os.X_OK):
                return run(tests, "%s not built" % p)
        daemon.start()
        only = sys.argv[1:]
        return run([t for t in tests if not only or t.__name__ in only])
    finally:
        daemon.close()
