"""Bad input against the real daemon (build/rotord, bearer token on).

Each case sends raw bytes on its own loopback connection and expects a
given 4xx status with a problem document (Content-Type
application/problem+json, a JSON object with "type", "title" and the same
"status"); after every case GET /healthz must answer 200.  Slow-loris: a
connection that sends its headers a byte per second must not hold up other
clients, and idle and slow connections must be closed by the daemon.

Cases marked known="Rn" are open bugs (docs/reliability.md): when they
fail they count as XFAIL (not a failure), when they pass they print XPASS
so the mark can be dropped.  BADINPUT_STRICT=1 turns XFAIL into failures.

Stdlib only; prints "N passed, N failed" last.
"""
import http.client
import json
import os
import socket
import sys
import threading
import time
import uuid

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import BUILD, Daemon  # noqa: E402

ROTORD = os.path.join(BUILD, "rotord")
TOKEN = "badinput-" + uuid.uuid4().hex
STRICT = os.environ.get("BADINPUT_STRICT") == "1"
D = None
UNKNOWN_ID = "0123456789abcdef0123456789abcdef"


def raw_request(method, path, body=b"", headers=None, ctype="application/json", auth=True,
                content_length=True, version="HTTP/1.1"):
    if isinstance(body, str):
        body = body.encode("utf-8", "surrogatepass")
    lines = ["%s %s %s" % (method, path, version), "Host: 127.0.0.1"]
    if auth:
        lines.append("Authorization: Bearer " + TOKEN)
    if ctype is not None and method in ("POST", "PUT", "PATCH"):
        lines.append("Content-Type: " + ctype)
    if content_length and (body or method in ("POST", "PUT", "PATCH")):
        lines.append("Content-Length: %d" % len(body))
    for k, v in (headers or []):
        lines.append("%s: %s" % (k, v))
    return ("\r\n".join(lines) + "\r\n\r\n").encode("latin-1") + body


def exchange(data, method="GET", timeout=20):
    """Sends raw bytes; returns (status, headers dict, body bytes); status 0
    when the daemon closed without an answer."""
    s = socket.create_connection(("127.0.0.1", D.port), timeout=timeout)
    try:
        try:
            s.sendall(data)
        except (BrokenPipeError, ConnectionResetError):
            pass   # answered early and closed: read what it said
        r = http.client.HTTPResponse(s, method=method)
        try:
            r.begin()
        except (http.client.RemoteDisconnected, ConnectionResetError):
            return 0, {}, b""
        try:
            body = r.read()
        except (http.client.IncompleteRead, ConnectionResetError) as e:
            body = getattr(e, "partial", b"")
        return r.status, {k.lower(): v for k, v in r.getheaders()}, body
    finally:
        s.close()


def healthz():
    s, h, b = exchange(b"GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
    return s


class Case:
    def __init__(self, name, data, want, method="POST", known=None):
        self.name, self.data, self.want, self.method, self.known = \
            name, data, want if isinstance(want, tuple) else (want,), method, known

    def run(self):
        """Returns None when fine, else the reason."""
        try:
            s, h, b = exchange(self.data, self.method)
        except socket.timeout:
            return "no answer within 20 s"
        why = None
        if s not in self.want:
            why = "status %s, want %s; body %r" % (s, self.want, b[:200])
        elif h.get("content-type", "").split(";")[0].strip() != "application/problem+json":
            why = "Content-Type %r, want application/problem+json; body %r" % (
                h.get("content-type"), b[:120])
        else:
            try:
                doc = json.loads(b)
                if not (isinstance(doc, dict) and doc.get("status") == s and "title" in doc
                        and "type" in doc):
                    why = "not a problem document: %r" % b[:200]
            except ValueError:
                why = "body is not JSON: %r" % b[:200]
        try:
            hs = healthz()
        except OSError as e:
            hs = "error %s" % e
        if hs != 200:
            why = (why + "; " if why else "") + "/healthz then answered %s" % hs
        return why


def post(name, body, want=400, path="/v1/jobs", known=None, **kw):
    return Case(name, raw_request("POST", path, body, **kw), want, "POST", known)


def get(name, path, want=404, known=None, method="GET", **kw):
    return Case(name, raw_request(method, path, **kw), want, method, known)


def req(**kw):
    d = {"analysis": "response"}
    d.update(kw)
    return json.dumps(d)


def nest(depth, leaf="1"):
    return '{"a":' * depth + leaf + "}" * depth


def cases():
    C = []
    # --- broken JSON -----------------------------------------------------
    for name, body in [
            ("empty body", ""), ("lone brace", "{"), ("unterminated object",
                                                    '{"analysis":"response"'),
            ("trailing comma", '{"analysis":"response",}'), ("array document", "[1,2,3]"),
            ("string document", '"response"'), ("null document", "null"),
            ("number document", "42"),
            ("single quotes", "{'analysis':'response'}"),
            ("trailing garbage", '{"analysis":"response"} x'),
            ("two documents", '{"analysis":"response"}{"analysis":"response"}'),
            ("comment", '{"analysis":"response" /* c */}'),
            ("unquoted key", '{analysis:"response"}'),
            ("byte order mark", '\ufeff{"analysis":"response"}'),
            ("NUL byte in the document", '{"analysis":"resp\x00onse"}'),
            ("raw control character in a string", '{"analysis":"resp\x01onse"}'),
            ("bad escape", '{"analysis":"resp\\qonse"}')]:
        C.append(post("broken JSON: " + name, body))
    # --- wrong types -----------------------------------------------------
    for name, body in [
            ("analysis number", '{"analysis":1}'), ("analysis null", '{"analysis":null}'),
            ("analysis missing", '{"speed":2400}'), ("analysis unknown", req(analysis="fft")),
            ("speed string", req(speed="2400")), ("G bool", req(G=True)),
            ("rub array", req(rub=[])), ("rub flag string", req(rub={"disk1": "yes"})),
            ("rub unknown disk", req(rub={"disk9": True})),
            ("solver string", req(solver="fast")),
            ("steps_per_rev fractional", req(solver={"steps_per_rev": 256.5})),
            ("output.nodes string", req(output={"nodes": "disk1"})),
            ("output.nodes unknown node", req(output={"nodes": ["disk7"]})),
            ("model array", req(model=[])),
            ("sweep on a response", req(sweep={"param": "speed", "from": 1, "to": 2, "step": 1})),
            ("maneuver.sense 0", req(maneuver={"sense": 0})),
            ("attitude unknown", req(attitude="upside-down"))]:
        C.append(post("wrong type: " + name, body))
    # --- out of range and non-finite numbers -----------------------------
    for name, body in [
            ("speed negative", req(speed=-1)), ("speed zero", req(speed=0)),
            ("speed 1e999", '{"analysis":"response","speed":1e999}'),
            ("speed -1e999", '{"analysis":"response","speed":-1e999}'),
            ("speed NaN literal", '{"analysis":"response","speed":NaN}'),
            ("speed Infinity literal", '{"analysis":"response","speed":Infinity}'),
            ("G negative", req(G=-1)), ("G too large", req(G=51)),
            ("steps_per_rev 15", req(solver={"steps_per_rev": 15})),
            ("steps_per_rev 4097", req(solver={"steps_per_rev": 4097})),
            ("max_iter 0", req(solver={"max_iter": 0})),
            ("record_revs 1e20", req(solver={"record_revs": 1e20})),
            ("integer past int64", '{"analysis":"response","solver":{"max_iter":'
                                   '9223372036854775808}}'),
            ("tol 0", req(solver={"tol": 0})),
            ("sweep step 0", json.dumps({"analysis": "bifurcation", "sweep": {
                "param": "speed", "from": 500, "to": 600, "step": 0}})),
            ("sweep step negative", json.dumps({"analysis": "bifurcation", "sweep": {
                "param": "speed", "from": 500, "to": 600, "step": -1}})),
            ("sweep 2001 points", json.dumps({"analysis": "bifurcation", "sweep": {
                "param": "speed", "from": 1, "to": 2001, "step": 1}})),
            ("sweep total steps cap", json.dumps({"analysis": "bifurcation", "sweep": {
                "param": "speed", "from": 1, "to": 2000, "step": 1},
                "solver": {"transient_revs": 100000}})),
            ("sweep unknown param", json.dumps({"analysis": "bifurcation", "sweep": {
                "param": "colour", "values": [1, 2]}})),
            ("max_points 1e7", req(output={"max_points": 10000000})),
            ("shaft E negative", req(model={"shaft": {"E": -1}})),
            ("no shaft elements", req(model={"shaft": {"elements": []}})),
            ("disk on node 99", req(model={"disks": {"disk1": {"node": 99}}})),
            ("17 disks", req(model={"disks": {"d%d" % i: {"node": 2, "m": 1, "Id": 0.1,
                                                          "Ip": 0.1} for i in range(17)}})),
            ("every bearing removed", req(model={"bearings": {"bearing1": None,
                                                              "bearing2": None}}))]:
        C.append(post("out of range: " + name, body))
    # --- unknown fields and duplicate keys -------------------------------
    C.append(post("unknown field at the top", req(spede=3)))
    C.append(post("unknown field in solver", req(solver={"step_per_rev": 64})))
    C.append(post("unknown field in the model", req(model={"shaft": {"colour": "red"}})))
    C.append(post("duplicate top-level key", '{"analysis":"response","analysis":"campbell"}'))
    C.append(post("duplicate nested key",
                  '{"analysis":"response","solver":{"tol":1e-10,"tol":1e-9}}'))
    # --- nesting ---------------------------------------------------------
    C.append(post("50-deep object in the model", '{"analysis":"response","model":%s}' % nest(50)))
    C.append(post("50-deep arrays", '{"analysis":"response","speed":%s}' % ("[" * 50 + "]" * 50)))
    C.append(post("100000-deep arrays", "[" * 100000 + "]" * 100000, want=(400, 413)))
    # --- size ------------------------------------------------------------
    big = b'{"analysis":"response","pad":"' + b"x" * (10 * 1024 * 1024) + b'"}'
    C.append(post("10 MB body", big, want=413))
    chunked = (b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + TOKEN.encode() +
               b"\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n" +
               b"".join(b"100000\r\n" + b" " * 0x100000 + b"\r\n" for _ in range(3)) +
               b"0\r\n\r\n")
    C.append(Case("3 MB chunked body", chunked, 411))
    # --- invalid UTF-8 and odd strings -----------------------------------
    for name, body in [
            ("invalid continuation byte", b'{"analysis":"resp\xc3\x28onse"}'),
            ("overlong encoding", b'{"analysis":"\xc0\xafresponse"}'),
            ("lone surrogate escape", b'{"analysis":"\\ud800"}'),
            ("invalid UTF-8 in a key", b'{"\xff\xfe":1,"analysis":"response"}'),
            ("NUL escape in a key", b'{"analysis":"response","a\\u0000b":1}')]:
        C.append(post("UTF-8: " + name, body))
    # --- odd methods -----------------------------------------------------
    for m, path in [("PUT", "/v1/jobs"), ("PATCH", "/v1/jobs/" + UNKNOWN_ID), ("TRACE", "/"),
                    ("TRACE", "/v1/jobs"), ("OPTIONS", "/v1/jobs"), ("DELETE", "/v1/jobs"),
                    ("POST", "/healthz"), ("PUT", "/v1/validate"), ("BREW", "/v1/jobs"),
                    ("DELETE", "/v1/presets/paper")]:
        C.append(Case("method %s %s" % (m, path), raw_request(m, path, b"{}" if m in (
            "PUT", "PATCH", "POST") else b""), 405, m))
    # --- job ids ---------------------------------------------------------
    for path in ["/v1/jobs/../../etc/passwd", "/v1/jobs/%2e%2e", "/v1/jobs/%2e%2e%2f%2e%2e%2fetc",
                 "/v1/jobs/..%2f..%2fetc%2fpasswd/result", "/v1/jobs/" + "a" * 5000,
                 "/v1/jobs/" + UNKNOWN_ID.upper(), "/v1/jobs/" + UNKNOWN_ID[:31],
                 "/v1/jobs/" + UNKNOWN_ID + "0", "/v1/jobs/" + UNKNOWN_ID[:30] + "%00",
                 "/v1/jobs/" + UNKNOWN_ID, "/v1/jobs/" + UNKNOWN_ID + "/result",
                 "/v1/jobs//result", "/v1/jobs/%20" + UNKNOWN_ID[1:], "/v1/nothing",
                 "/../../etc/passwd"]:
        C.append(get("job id " + path[:60], path, (404, 414) if len(path) > 4000 else 404))
    C.append(get("DELETE an unknown job", "/v1/jobs/" + UNKNOWN_ID, 404, method="DELETE"))
    # R1 (fixed in 8b49b25): this freed an uninitialised pointer
    C.append(get("events of an unknown job", "/v1/jobs/%s/events" % UNKNOWN_ID, 404))
    C.append(get("events of a traversal id", "/v1/jobs/..%2f..%2f/events", 404))
    for q in ["limit=-1", "limit=abc", "limit=100000000000000000000", "status=bogus",
              "after=zzz", "after=../../x"]:
        C.append(get("list ?" + q, "/v1/jobs?" + q, 400))
    # --- headers ---------------------------------------------------------
    C.append(get("70 KB header", "/v1/jobs", (400, 413, 431),
                 headers=[("X-Big", "x" * 70000)]))
    C.append(get("2000 headers", "/v1/jobs", (400, 413, 431),
                 headers=[("X-H%d" % i, "v") for i in range(2000)]))
    C.append(post("Idempotency-Key of 300 characters", req(G=0.5),
                  headers=[("Idempotency-Key", "k" * 300)]))
    C.append(post("Idempotency-Key with a control character", req(G=0.5),
                  headers=[("Idempotency-Key", "a\x01b")]))
    C.append(post("Content-Type text/plain", req(), want=415, ctype="text/plain"))
    C.append(post("missing Content-Type", req(), want=415, ctype=None))
    C.append(post("Content-Type application/jsonx", req(), want=415,
                  ctype="application/jsonx"))
    C.append(post("Content-Length not a number", req(), content_length=False,
                  headers=[("Content-Length", "abc")], want=(400, 413)))
    C.append(post("Content-Length past 2^64", req(), content_length=False,
                  headers=[("Content-Length", "99999999999999999999999")], want=(400, 413)))
    C.append(post("Content-Length and chunked together", "5\r\n{\"a\":\r\n0\r\n\r\n",
                  content_length=True, headers=[("Transfer-Encoding", "chunked")],
                  want=(400,)))
    C.append(Case("no Host header", b"GET /v1/jobs HTTP/1.1\r\nAuthorization: Bearer " +
                  TOKEN.encode() + b"\r\n\r\n", 400, "GET"))
    C.append(Case("malformed request line", b"GET\r\n\r\n", 400, "GET"))
    C.append(Case("HTTP/2.0 request line", raw_request("GET", "/v1/jobs", version="HTTP/2.0"),
                  (400, 505), "GET"))
    C.append(Case("header without a colon", b"GET /v1/jobs HTTP/1.1\r\nHost: x\r\n"
                  b"Authorization: Bearer " + TOKEN.encode() + b"\r\nnocolon\r\n\r\n",
                  400, "GET"))
    # --- request heads the gate answers (server/gate.c, R3) ---------------
    auth = b"Authorization: Bearer " + TOKEN.encode() + b"\r\n"
    C.append(Case("TLS handshake on the HTTP port",
                  b"\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03" + os.urandom(64), 400))
    C.append(Case("obsolete line folding", b"GET /v1/jobs HTTP/1.1\r\nHost: x\r\n" + auth +
                  b"X-A: a\r\n b\r\n\r\n", 400, "GET"))
    C.append(Case("whitespace before a colon", b"GET /v1/jobs HTTP/1.1\r\nHost : x\r\n" +
                  auth + b"\r\n", 400, "GET"))
    C.append(Case("two Host headers", b"GET /v1/jobs HTTP/1.1\r\nHost: x\r\nHost: y\r\n" +
                  auth + b"\r\n", 400, "GET"))
    C.append(Case("a bare CR in a header", b"GET /v1/jobs HTTP/1.1\r\nHost: x\r\nX-A: a\rb\r\n" +
                  auth + b"\r\n", 400, "GET"))
    C.append(Case("NUL in the request line", b"GET /v1/\x00jobs HTTP/1.1\r\nHost: x\r\n\r\n",
                  400, "GET"))
    C.append(Case("HTTP/0.9 request line", b"GET /v1/jobs\r\n\r\n", 400, "GET"))
    C.append(Case("20 KB request line", raw_request("GET", "/v1/" + "a" * 20000), (414,), "GET"))
    C.append(Case("differing Content-Length values", raw_request(
        "POST", "/v1/jobs", req(), content_length=False,
        headers=[("Content-Length", "22"), ("Content-Length", "23")]), 400))
    C.append(post("Transfer-Encoding gzip, chunked", "0\r\n\r\n", content_length=False,
                  headers=[("Transfer-Encoding", "gzip, chunked")], want=501))
    C.append(post("Transfer-Encoding chunked, gzip", "0\r\n\r\n", content_length=False,
                  headers=[("Transfer-Encoding", "chunked, gzip")], want=400))
    body = req(G=0.5).encode()
    C.append(post("a well-formed chunked body", b"%x\r\n%s\r\n0\r\n\r\n" % (len(body), body),
                  content_length=False, headers=[("Transfer-Encoding", "chunked")], want=411))
    C.append(post("a malformed chunked body", b"zz\r\n{}\r\n0\r\n\r\n",
                  content_length=False, headers=[("Transfer-Encoding", "chunked")], want=411))
    return C


# --- slow-loris ------------------------------------------------------------
def slowloris(seconds, byte_interval=1.0):
    """Opens a connection that sends headers a byte per byte_interval.
    Returns (a thread, a dict filled with 'closed_after' when the daemon
    closed the connection, else None at the end)."""
    state = {"closed_after": None}
    data = raw_request("GET", "/v1/jobs", headers=[("X-Slow", "s" * 4096)])

    def run():
        s = socket.create_connection(("127.0.0.1", D.port), timeout=5)
        t0 = time.time()
        try:
            for i in range(len(data) - 4):   # never finishes the headers
                if time.time() - t0 > seconds:
                    break
                s.send(data[i:i + 1])
                time.sleep(byte_interval)
                s.setblocking(False)
                try:
                    if s.recv(1024) == b"":
                        state["closed_after"] = time.time() - t0
                        return
                except BlockingIOError:
                    pass
                finally:
                    s.setblocking(True)
        except OSError:
            state["closed_after"] = time.time() - t0
        finally:
            s.close()

    th = threading.Thread(target=run, daemon=True)
    th.start()
    return th, state


def slowloris_case_concurrent():
    """32 slow-loris connections open: other clients are served."""
    threads = [slowloris(6, 0.5) for _ in range(32)]
    time.sleep(1)
    t0 = time.time()
    served = 0
    while time.time() - t0 < 4:
        s, h, b = exchange(raw_request("GET", "/v1/jobs?limit=1"))
        if s != 200:
            return "GET /v1/jobs answered %s while slow connections were open" % s
        if healthz() != 200:
            return "/healthz failed while slow connections were open"
        served += 1
    for th, st in threads:
        th.join(10)
    if served < 10:
        return "only %d requests served in 4 s next to slow connections" % served
    return None


def half_head_gets_408():
    """A head that stops half way gets a 408 problem document once the
    header deadline (3 s here) passes, then the connection is closed."""
    s = socket.create_connection(("127.0.0.1", D.port), timeout=20)
    t0 = time.time()
    try:
        s.sendall(b"GET /v1/jobs HTTP/1.1\r\nHost")
        r = http.client.HTTPResponse(s, method="GET")
        try:
            r.begin()
        except (http.client.RemoteDisconnected, ConnectionResetError, socket.timeout) as e:
            return "no answer to a half head: %r" % e
        took = time.time() - t0
        doc = json.loads(r.read())
        if r.status != 408 or doc.get("status") != 408 or \
                r.getheader("Content-Type") != "application/problem+json":
            return "half head: %s %r" % (r.status, doc)
        if not 2 < took < 8:
            return "half head answered after %.1f s, deadline 3 s" % took
        return None if s.recv(100) == b"" else "the connection stayed open after the 408"
    finally:
        s.close()


def closed_unanswered(s, t0, within, what):
    """None when the daemon closes s, sending nothing more, within `within`
    seconds of t0; else the reason.  Closes s."""
    try:
        try:
            r = s.recv(100)
        except socket.timeout:
            return "%s was still open after %.0f s" % (what, time.time() - t0)
        took = time.time() - t0
        return None if r == b"" and took < within else "%s: %r after %.0f s" % (what, r, took)
    finally:
        s.close()


def silent_connection_closed():
    """A connection that sends nothing is closed at the deadline, unanswered."""
    s = socket.create_connection(("127.0.0.1", D.port), timeout=20)
    return closed_unanswered(s, time.time(), 8, "a silent connection")


def pipelined_and_kept_alive():
    """Requests after the first on a kept-alive connection bypass the gate
    (server/gate.h) and are still served, pipelined or not."""
    one = b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n"
    s = socket.create_connection(("127.0.0.1", D.port), timeout=10)
    try:
        s.sendall(one * 3)
        got = b""
        while got.count(b"HTTP/1.1 200") < 3:
            b = s.recv(65536)
            if not b:
                return "closed after %d answers" % got.count(b"HTTP/1.1 200")
            got += b
        s.sendall(one)
        r = http.client.HTTPResponse(s, method="GET")
        r.begin()
        return None if r.status == 200 else "the fourth request answered %s" % r.status
    finally:
        s.close()


def half_closed_connections_are_closed():
    """A client that half-closes after its request gets its answer and then
    the daemon's FIN within 2 s (under libmicrohttpd's epoll mode these sat
    in CLOSE-WAIT until the 30 s timeout: R8)."""
    body = b"{}"
    sends = {
        "GET": b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n",
        "POST with body": b"POST /v1/validate HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " +
        TOKEN.encode() + b"\r\nContent-Type: application/json\r\nContent-Length: 2\r\n\r\n" +
        body,
        "answer then half a request": b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\nGET /heal",
        "half a body": b"POST /v1/validate HTTP/1.1\r\nHost: x\r\nContent-Length: 100\r\n"
        b"Content-Type: application/json\r\n\r\n{\"a\":",
    }
    for name, data in sends.items():
        s = socket.create_connection(("127.0.0.1", D.port), timeout=2)
        try:
            s.sendall(data)
            s.shutdown(socket.SHUT_WR)
            t0 = time.time()
            try:
                while s.recv(65536):
                    pass
            except socket.timeout:
                return "%s: no FIN from the daemon within 2 s" % name
            except ConnectionResetError:
                pass
            if time.time() - t0 > 2:
                return "%s: closed only after %.1f s" % (name, time.time() - t0)
        finally:
            s.close()
    return None


def large_head_below_the_limit():
    """A 15 KB head is served (the 16 KiB limit does not reject less)."""
    s, h, b = exchange(raw_request("GET", "/v1/jobs?limit=1", headers=[("X-Pad", "p" * 15000)]))
    return None if s == 200 else "a 15 KB head answered %s" % s


def idle_connection_closed():
    """A kept-alive connection left idle after its answer is closed at the
    deadline (server/conn_guard.c)."""
    s = socket.create_connection(("127.0.0.1", D.port), timeout=40)
    t0 = time.time()
    s.sendall(b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n")
    r = http.client.HTTPResponse(s, method="GET")
    r.begin()
    r.read()
    return closed_unanswered(s, t0, 40, "an idle kept-alive connection")


def byte_per_second_closed():
    """The daemon runs with --header-timeout 3: headers that trickle in two
    bytes a second are cut off after about 3 s (R4, fixed by the header
    guard, server/conn_guard.c)."""
    th, st = slowloris(20, 0.5)
    th.join(25)
    if st["closed_after"] is None:
        return "a connection sending header bytes slowly was not closed in 20 s"
    if st["closed_after"] > 8:
        return "the slow connection was closed only after %.1f s" % st["closed_after"]
    return None


def main():
    global D
    if not os.access(ROTORD, os.X_OK):
        print("SKIP: %s not built\n0 passed, 0 failed" % ROTORD)
        return 0
    D = Daemon(ROTORD, args=["--workers", "1", "--header-timeout", "3"], token=TOKEN).start()
    passed = failed = xfail = 0
    t_start = time.time()
    try:
        all_cases = cases()
        extra = [("slow-loris: 32 slow connections do not block others",
                  slowloris_case_concurrent, None),
                 ("slow-loris: trickling headers are closed by the header deadline",
                  byte_per_second_closed, None),
                 ("a head that stops half way gets 408", half_head_gets_408, None),
                 ("a silent connection is closed", silent_connection_closed, None),
                 ("pipelined and kept-alive requests are served", pipelined_and_kept_alive,
                  None),
                 ("a 15 KB head is served", large_head_below_the_limit, None),
                 ("half-closed connections are closed after the answer",
                  half_closed_connections_are_closed, None),
                 ("an idle kept-alive connection is closed", idle_connection_closed, None)]
        runs = [(c.name, c.run, c.known) for c in all_cases] + extra
        only = sys.argv[1:]
        for name, fn, known in runs:
            if only and not any(o in name for o in only):
                continue
            t0 = time.time()
            if D.proc.poll() is not None:
                D.start()   # a crash is that case's failure; later cases still run
            why = fn()
            dt = time.time() - t0
            if why is None:
                passed += 1
                print("%s %s (%.2f s)" % ("XPASS" if known else "PASS", name, dt))
            elif known and not STRICT:
                xfail += 1
                passed += 1
                print("XFAIL %s [%s]: %s" % (name, known, why))
            else:
                failed += 1
                print("FAIL %s: %s" % (name, why))
            sys.stdout.flush()
        leaked = [line for line in D.lines if TOKEN in line]
        if leaked:
            failed += 1
            print("FAIL the token appears in the log: %r" % leaked[0][:200])
    finally:
        D.close()
    print("bad input: %d cases in %.1f s, %d known bugs (XFAIL)" % (
        passed + failed, time.time() - t_start, xfail))
    print("%d passed, %d failed" % (passed, failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
