"""rotord's HTTP, queue, cancel and restart behaviour against build/rotord-fake
(the daemon linked with tests/fake/fake_job.c: tasks that sleep), so that
nothing here depends on the physics.  Stdlib only."""
import http.client
import json
import os
import signal
import sys
import time
import uuid

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import BUILD, Daemon, check, check_clean_sigterm_exit, run_with_daemon  # noqa: E402

FAKE = os.path.join(BUILD, "rotord-fake")
TOKEN = "t0k3n-" + uuid.uuid4().hex
D = None   # the shared daemon: 2 workers, bearer token


def req(tasks=1, ms=50, **kw):
    fake = {"tasks": tasks, "ms": ms}
    fake.update(kw)
    # a unique ms value keeps requests apart from the result cache
    return {"analysis": "response", "fake": fake}


_used_ms = set()


def uniq_ms(base=50):
    """base plus a random 0..999 ms, never a value this run has used: equal
    fake requests would meet in the result cache."""
    while True:
        ms = base + (uuid.uuid4().int % 1000)
        if ms not in _used_ms:
            _used_ms.add(ms)
            return ms


def test_submit_poll_result():
    s, h, doc = D.json("POST", "/v1/jobs", req(tasks=3, ms=uniq_ms(20)))
    check(s == 202, (s, doc))
    check(h["location"] == "/v1/jobs/" + doc["id"], h)
    check(doc["status"] in ("accepted", "running"), doc)
    check(len(doc["id"]) == 32 and all(c in "0123456789abcdef" for c in doc["id"]))
    for k in ("id", "status", "progress", "created", "started", "finished", "request_hash",
              "links"):
        check(k in doc, k)
    done = D.wait_status(doc["id"])
    check(done["status"] == "successful" and done["progress"] == 100, done)
    check(done["finished"] is not None and done["started"] is not None, done)
    s, h, res = D.json("GET", "/v1/jobs/%s/result" % doc["id"])
    check(s == 200 and h["content-type"] == "application/json", (s, h))
    check(res["schema"] == "rotor-result/1", res)
    check(res["request_hash"] == doc["request_hash"], res)
    check(sorted(res["fake"]["order"]) == [0, 1, 2], res)


def test_cache_hit_returns_the_successful_job():
    body = req(ms=uniq_ms(10))
    first = D.submit(body)
    D.wait_status(first["id"])
    s, h, doc = D.json("POST", "/v1/jobs", body)
    check(s == 200 and doc["cached"] is True and doc["id"] == first["id"], (s, doc))
    # a differently written but equal request hits the cache too
    s, h, doc = D.json("POST", "/v1/jobs", {"fake": dict(reversed(list(body["fake"].items()))),
                                           "analysis": "response"})
    check(s == 200 and doc["id"] == first["id"], (s, doc))


def test_cache_serves_only_this_engines_results():
    """A result is served from the cache only to the engine that computed
    it (its digest, rotord_engine_info): after an upgrade, or for rows of
    a store older than the engine column, the request runs again."""
    import sqlite3
    body = req(ms=uniq_ms(700))
    first = D.submit(body)
    D.wait_status(first["id"])
    s, _, m = D.http("GET", "/metrics")
    engine = [ln for ln in m.decode().splitlines() if ln.startswith("rotord_engine_info{")]
    check(engine == ['rotord_engine_info{engine="fake-engine"} 1'], engine)
    db = sqlite3.connect(os.path.join(D.data, "rotord.db"), timeout=10)
    try:
        got = db.execute("SELECT engine FROM jobs WHERE id = ?", (first["id"],)).fetchall()
        check(got == [("fake-engine",)], got)
        db.execute("UPDATE jobs SET engine = 'an-older-engine' WHERE id = ?", (first["id"],))
        db.commit()
    finally:
        db.close()
    s, h, again = D.json("POST", "/v1/jobs", body)
    check(s == 202 and again["id"] != first["id"], (s, again))
    D.wait_status(again["id"])
    s, h, third = D.json("POST", "/v1/jobs", body)
    check(s == 200 and third["cached"] is True and third["id"] == again["id"], (s, third))
    # the first job and its result are still there, by id
    s, _, old = D.json("GET", "/v1/jobs/%s/result" % first["id"])
    check(s == 200 and old["request_hash"] == first["request_hash"], s)


def test_idempotency_key_returns_the_same_job():
    key = uuid.uuid4().hex
    body = req(ms=uniq_ms(300))
    s1, h1, a = D.json("POST", "/v1/jobs", body, {"Idempotency-Key": key})
    s2, h2, b = D.json("POST", "/v1/jobs", body, {"Idempotency-Key": key})
    check(s1 == 202 and s2 == 202 and a["id"] == b["id"], (s1, s2, a, b))
    check(h2["location"] == "/v1/jobs/" + a["id"])
    # another request for the same key: tasks=2 keeps it different from the
    # first whatever uniq_ms draws (two draws can meet: 300 + r1 = 400 + r2)
    s3, h3, c = D.json("POST", "/v1/jobs", req(tasks=2, ms=uniq_ms(400)),
                       {"Idempotency-Key": key})
    check(s3 == 422 and h3["content-type"] == "application/problem+json", (s3, c))
    D.wait_status(a["id"])


def test_bad_request_is_400_with_pointers():
    s, h, doc = D.json("POST", "/v1/jobs", {"analysis": "nope", "typo": 1})
    check(s == 400 and h["content-type"] == "application/problem+json", (s, h))
    check(doc["status"] == 400 and "title" in doc and "type" in doc, doc)
    ptrs = sorted(e["pointer"] for e in doc["errors"])
    check(ptrs == ["/analysis", "/typo"], ptrs)
    s, h, doc = D.json("POST", "/v1/jobs", b'{"analysis":"response","analysis":"response"}',
                       {"Content-Type": "application/json"})
    check(s == 400, "duplicate keys must be rejected")
    s, h, doc = D.json("POST", "/v1/jobs", b'{"analysis":"response"}\x00{"x":1}',
                       {"Content-Type": "application/json"})
    check(s == 400, "a NUL byte must not cut the body short")
    s, h, doc = D.json("POST", "/v1/jobs", b'{not json', {"Content-Type": "application/json"})
    check(s == 400 and doc["status"] == 400, (s, doc))


def test_missing_or_wrong_token_is_401():
    for tok in (None, "wrong-token", ""):
        hdr = {} if tok is None else {"Authorization": "Bearer " + tok}
        s, h, doc = D.json("GET", "/v1/jobs", headers=hdr, token=None)
        check(s == 401 and h.get("www-authenticate", "").startswith("Bearer"), (tok, s, h))
        check(h["content-type"] == "application/problem+json")
    s, h, doc = D.json("GET", "/v1/jobs", headers={"Authorization": "Basic " + TOKEN},
                       token=None)
    check(s == 401)
    s, h, doc = D.json("GET", "/v1/jobs", token="other-token-1234")
    check(s == 200, "every token of the file is accepted")
    for path in ("/healthz", "/readyz", "/metrics", "/openapi.json", "/"):
        s, h, b = D.http("GET", path, token=None)
        check(s != 401, (path, s))
    check(not any(TOKEN in line for line in D.lines), "the token appears in the log")


def test_body_too_large_is_413():
    # Content-Length over the cap: answered before the body is sent
    conn = http.client.HTTPConnection("127.0.0.1", D.port, timeout=10)
    conn.putrequest("POST", "/v1/jobs")
    conn.putheader("Authorization", "Bearer " + TOKEN)
    conn.putheader("Content-Type", "application/json")
    conn.putheader("Content-Length", str(1024 * 1024 + 1))
    conn.endheaders()
    r = conn.getresponse()
    check(r.status == 413 and r.getheader("Content-Type") == "application/problem+json",
          r.status)
    check(json.loads(r.read())["status"] == 413)
    conn.close()
    # chunked: refused before the body is read (411), see server/http.c
    conn = http.client.HTTPConnection("127.0.0.1", D.port, timeout=10)
    conn.putrequest("POST", "/v1/jobs")
    conn.putheader("Authorization", "Bearer " + TOKEN)
    conn.putheader("Content-Type", "application/json")
    conn.putheader("Transfer-Encoding", "chunked")
    conn.endheaders()
    chunk = b"a" * 65536
    status = None
    try:
        for _ in range(20):
            conn.send(b"%x\r\n%s\r\n" % (len(chunk), chunk))
        conn.send(b"0\r\n\r\n")
    except (BrokenPipeError, ConnectionResetError):
        pass
    try:
        status = conn.getresponse().status
    except (ConnectionResetError, http.client.RemoteDisconnected):
        status = "closed"
    conn.close()
    check(status == 411, status)


def test_wrong_content_type_is_415():
    s, h, doc = D.json("POST", "/v1/jobs", b'{"analysis":"response"}',
                       {"Content-Type": "text/plain"})
    check(s == 415 and doc["status"] == 415, (s, doc))
    s, h, doc = D.json("POST", "/v1/jobs", b'{"analysis":"response"}', {})
    check(s == 415, s)
    s, h, doc = D.json("POST", "/v1/validate", b'{"analysis":"response"}',
                       {"Content-Type": "application/json; charset=utf-8"})
    check(s == 200, (s, doc))


def test_unknown_and_malformed_ids_are_404():
    for path in ("/v1/jobs/" + "0" * 32, "/v1/jobs/abc", "/v1/jobs/" + "A" * 32,
                 "/v1/jobs/" + "0" * 33, "/v1/jobs/..%2F..%2Fetc%2Fpasswd",
                 "/v1/jobs/../../etc/passwd", "/v1/jobs/" + "0" * 32 + "/result",
                 "/v1/jobs/zz/events", "/v1/jobs/" + "0" * 32 + "/events",
                 "/v1/nothing", "/nothing", "/v1/jobs/"):
        s, h, doc = D.json("GET", path)
        check(s == 404 and h["content-type"] == "application/problem+json", (path, s))
    s, h, doc = D.json("DELETE", "/v1/jobs/" + "f" * 32)
    check(s == 404, s)
    s, h, doc = D.json("PUT", "/v1/jobs")
    check(s == 405 and "POST" in h["allow"], (s, h))


def test_result_of_running_job_is_409():
    doc = D.submit(req(ms=uniq_ms(1500)))
    s, h, p = D.json("GET", "/v1/jobs/%s/result" % doc["id"])
    check(s == 409 and p["status"] == 409 and "retry-after" in h, (s, p))
    D.json("DELETE", "/v1/jobs/" + doc["id"])


def test_failed_job_serves_its_problem():
    doc = D.submit(req(ms=uniq_ms(10), fail=True))
    done = D.wait_status(doc["id"])
    check(done["status"] == "failed" and done["error"]["status"] == 422, done)
    s, h, p = D.json("GET", "/v1/jobs/%s/result" % doc["id"])
    check(s == 422 and h["content-type"] == "application/problem+json", (s, p))


def test_cancel_stops_a_running_job_within_a_second():
    doc = D.submit(req(tasks=2, ms=20000 + uniq_ms(0)))
    D.wait_status(doc["id"], ("running",))
    deadline = time.time() + 1.0
    s, h, d = D.json("DELETE", "/v1/jobs/" + doc["id"])
    check(s == 200 and d["status"] == "dismissed", (s, d))
    # both workers are free again within a second
    check(D.wait_workers_idle(deadline), "workers still busy after 1 s")
    s, h, d = D.json("GET", "/v1/jobs/" + doc["id"])
    check(d["status"] == "dismissed", d)
    s, h, p = D.json("GET", "/v1/jobs/%s/result" % doc["id"])
    check(s == 404, s)


def test_etag_gives_304():
    doc = D.submit(req(ms=uniq_ms(10)))
    D.wait_status(doc["id"])
    s, h, b = D.http("GET", "/v1/jobs/" + doc["id"])
    check(s == 200 and "etag" in h and "retry-after" not in h, h)
    s2, h2, b2 = D.http("GET", "/v1/jobs/" + doc["id"], headers={"If-None-Match": h["etag"]})
    check(s2 == 304 and b2 == b"" and h2["etag"] == h["etag"], (s2, h2))
    s3, h3, b3 = D.http("GET", "/v1/jobs/" + doc["id"], headers={"If-None-Match": '"x"'})
    check(s3 == 200)
    s4, h4, b4 = D.http("GET", "/v1/jobs/" + doc["id"],
                        headers={"If-None-Match": '"x", W/%s' % h["etag"]})
    check(s4 == 304, s4)


def test_long_poll_returns_on_change_and_at_the_deadline():
    doc = D.submit(req(ms=uniq_ms(800)))
    s, h, cur = D.json("GET", "/v1/jobs/" + doc["id"])
    t0 = time.time()
    # waits for the next change of what we hold
    s, h2, new = D.json("GET", "/v1/jobs/%s?wait=20" % doc["id"],
                        headers={"If-None-Match": h["etag"]})
    dt = time.time() - t0
    check(s == 200 and h2["etag"] != h["etag"] and dt < 5, (s, dt))
    D.wait_status(doc["id"])
    # unchanged at the deadline: 304 after about the wait
    s, h, cur = D.json("GET", "/v1/jobs/" + doc["id"])
    t0 = time.time()
    s, h3, b = D.http("GET", "/v1/jobs/%s?wait=1" % doc["id"],
                      headers={"If-None-Match": h["etag"]})
    check(s == 304 and time.time() - t0 < 0.5, "a finished job does not change: answer now")
    s, h, b = D.http("GET", "/v1/jobs/%s?wait=x" % doc["id"])
    check(s == 400, s)


def test_sse_streams_progress_then_end():
    doc = D.submit(req(tasks=4, ms=uniq_ms(150), sequential=True))
    conn = http.client.HTTPConnection("127.0.0.1", D.port, timeout=20)
    conn.request("GET", "/v1/jobs/%s/events" % doc["id"],
                 headers={"Authorization": "Bearer " + TOKEN})
    r = conn.getresponse()
    check(r.status == 200 and r.getheader("Content-Type") == "text/event-stream")
    events, cur = [], {}
    while True:
        line = r.fp.readline()
        if not line:
            break
        line = line.decode().rstrip("\n")
        if line.startswith("event: "):
            cur["event"] = line[7:]
        elif line.startswith("data: "):
            cur["data"] = json.loads(line[6:])
        elif line == "" and cur:
            events.append(cur)
            cur = {}
            if events[-1]["event"] == "end":
                break
    conn.close()
    kinds = [e["event"] for e in events]
    check(kinds[-1] == "end" and events[-1]["data"]["status"] == "successful", kinds)
    prog = [e["data"]["progress"] for e in events if e["event"] == "progress"]
    check(len(prog) >= 3 and prog == sorted(prog) and prog[-1] == 100, prog)
    check(all(k == "progress" for k in kinds[:-1]))


def read_sse(port, job_id, timeout=30):
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout)
    conn.request("GET", "/v1/jobs/%s/events" % job_id,
                 headers={"Authorization": "Bearer " + TOKEN})
    r = conn.getresponse()
    text = r.read().decode()
    conn.close()
    return r.status, text


def test_many_streams_and_long_polls_at_once():
    import threading
    jobs = [D.submit(req(tasks=3, ms=100 + i, sequential=True))["id"] for i in range(8)]
    out, errors = [], []

    def sse(j):
        try:
            out.append(read_sse(D.port, j))
        except Exception as e:  # noqa: BLE001
            errors.append(repr(e))

    def poll(j):
        try:
            D.wait_status(j, timeout=30)
        except Exception as e:  # noqa: BLE001
            errors.append(repr(e))

    threads = [threading.Thread(target=sse, args=(j,)) for j in jobs for _ in range(5)]
    threads += [threading.Thread(target=poll, args=(j,)) for j in jobs for _ in range(5)]
    t0 = time.time()
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    check(not errors, errors[:3])
    check(len(out) == 40 and all(s == 200 and "event: end" in t for s, t in out),
          [o[1][-200:] for o in out if "event: end" not in o[1]][:2])
    check(time.time() - t0 < 20, "took %.1f s" % (time.time() - t0))
    s, h, b = D.http("GET", "/healthz")
    check(s == 200)


def test_list_is_newest_first_and_paged():
    ids = [D.submit(req(ms=uniq_ms(0) + 5000, tasks=1))["id"] for _ in range(5)]
    seen, after = [], None
    while True:
        path = "/v1/jobs?limit=2" + ("&after=" + after if after else "")
        s, h, page = D.json("GET", path)
        check(s == 200 and len(page["jobs"]) <= 2, (s, page))
        seen += [j["id"] for j in page["jobs"]]
        after = page["next"]
        if after is None:
            break
    pos = [seen.index(i) for i in ids]
    check(pos == sorted(pos, reverse=True), "newest first")
    check(len(seen) == len(set(seen)), "no job twice")
    s, h, page = D.json("GET", "/v1/jobs?status=accepted&limit=1000")
    check(all(j["status"] == "accepted" for j in page["jobs"]), page)
    for i in ids:
        D.json("DELETE", "/v1/jobs/" + i)
    s, h, page = D.json("GET", "/v1/jobs?status=dismissed&limit=1000")
    check(set(ids) <= {j["id"] for j in page["jobs"]})
    for bad in ("status=done", "limit=0", "after=zz"):
        s, h, b = D.json("GET", "/v1/jobs?" + bad)
        check(s == 400, bad)


def test_validate_preset_health_metrics_openapi():
    D.wait_status(D.submit(req(ms=uniq_ms(5)))["id"])
    s, h, doc = D.json("POST", "/v1/validate", {"analysis": "campbell"})
    check(s == 200 and doc["fake"]["tasks"] == 1, doc)
    s, h, doc = D.json("POST", "/v1/validate", {"analysis": 3})
    check(s == 400 and doc["errors"][0]["pointer"] == "/analysis", doc)
    s, h, doc = D.json("GET", "/v1/presets/paper")
    check(s == 200 and isinstance(doc, dict), s)
    s, h, doc = D.json("GET", "/healthz", token=None)
    check(s == 200)
    s, h, doc = D.json("GET", "/readyz", token=None)
    check(s == 200)
    s, h, b = D.http("GET", "/metrics", token=None)
    text = b.decode()
    check(s == 200 and h["content-type"].startswith("text/plain"), h)
    for needle in ('rotord_jobs{status="successful"}', "rotord_queue_depth ",
                   "rotord_workers_busy ", 'rotord_http_requests_total{route="/v1/jobs",code="202"}',
                   'rotord_job_duration_seconds_bucket{analysis="response",le="+Inf"}'):
        check(needle in text, needle)
    s, h, b = D.http("GET", "/", token=None)
    check(s == 200 and b"<html" in b.lower(), s)
    s, h, b = D.http("GET", "/openapi.json", token=None)
    if s == 200:
        spec = json.loads(b)
        routes = {"/v1/jobs", "/v1/jobs/{id}", "/v1/jobs/{id}/result", "/v1/jobs/{id}/events",
                  "/v1/validate", "/v1/presets", "/v1/presets/{name}", "/healthz", "/readyz", "/metrics",
                  "/openapi.json", "/"}
        check(set(spec["paths"]) == routes, set(spec["paths"]) ^ routes)
        check(spec["openapi"].startswith("3.1"), spec.get("openapi"))
        for path, ops in spec["paths"].items():
            for method in ops:
                if method not in ("get", "post", "delete"):
                    continue
                p = path.replace("{id}", "0" * 32)
                s2, h2, b2 = D.http(method.upper(), p, b"{}" if method == "post" else None,
                                    {"Content-Type": "application/json"})
                check(s2 not in (405,) and not (s2 == 404 and b"no such resource" in b2),
                      "openapi route %s %s is not served (%d)" % (method, path, s2))
    else:
        check(s == 404, s)


def test_queue_full_is_429_with_retry_after():
    d = Daemon(FAKE, args=["--workers", "1", "--queue-max", "2"]).start()
    try:
        a = d.submit(req(ms=5000))
        b = d.submit(req(ms=5001))
        s, h, p = d.json("POST", "/v1/jobs", req(ms=5002))
        check(s == 429 and int(h["retry-after"]) > 0 and p["status"] == 429, (s, h, p))
        # b waits behind a: a long poll on it ends at its deadline with 304
        s, h, cur = d.json("GET", "/v1/jobs/" + b["id"])
        check(cur["status"] == "accepted", cur)
        t0 = time.time()
        s, h2, body = d.http("GET", "/v1/jobs/%s?wait=1" % b["id"],
                             headers={"If-None-Match": h["etag"]})
        dt = time.time() - t0
        check(s == 304 and 0.9 < dt < 2.0, (s, dt))
        d.json("DELETE", "/v1/jobs/" + a["id"])
        s, h, p = d.json("POST", "/v1/jobs", req(ms=10))
        check(s == 202, "room again after a cancel: %d" % s)
        d.json("DELETE", "/v1/jobs/" + b["id"])
    finally:
        d.close()


def test_small_job_is_not_starved_by_a_big_sweep():
    d = Daemon(FAKE, args=["--workers", "1"]).start()
    try:
        big = d.submit(req(tasks=60, ms=50))      # about 3 s of tasks
        time.sleep(0.2)
        t0 = time.time()
        small = d.submit({"analysis": "campbell", "fake": {"tasks": 1, "ms": 50}})
        d.wait_status(small["id"])
        dt = time.time() - t0
        s, h, bigdoc = d.json("GET", "/v1/jobs/" + big["id"])
        check(bigdoc["status"] == "running", "the big job should still run")
        check(dt < 1.0, "small job took %.2f s behind the sweep" % dt)
        # a sequential job runs one task at a time, in order
        seq = d.submit(req(tasks=3, ms=20, sequential=True))
        d.wait_status(seq["id"], timeout=60)
        s, h, res = d.json("GET", "/v1/jobs/%s/result" % seq["id"])
        check(res["fake"]["order"] == [0, 1, 2], res)
        d.json("DELETE", "/v1/jobs/" + big["id"])
    finally:
        d.close()


def test_sigkill_and_restart_completes_every_accepted_job():
    d = Daemon(FAKE, args=["--workers", "1"]).start()
    try:
        ids = [d.submit(req(tasks=2, ms=150 + i))["id"] for i in range(6)]
        d.wait_status(ids[0], ("running", "successful"))
        time.sleep(0.1)
        d.proc.send_signal(signal.SIGKILL)
        d.proc.wait()
        d.start()
        done = [d.wait_status(i, timeout=30)["status"] for i in ids]
        print("kill -9 and restart: %d accepted, %d successful" %
              (len(ids), done.count("successful")))
        check(done == ["successful"] * len(ids), done)
        check(any("recovered" in l for l in d.lines), "restart should say it recovered jobs")
    finally:
        d.close()


def test_sigterm_drains_and_exits_0():
    d = Daemon(FAKE, args=["--workers", "1", "--drain-timeout", "1"]).start()
    try:
        long_job = d.submit(req(tasks=1, ms=4000))
        quick = d.submit(req(tasks=1, ms=30))
        d.wait_status(long_job["id"], ("running",))
        s, h, b = d.http("GET", "/v1/jobs/" + quick["id"])
        conn = http.client.HTTPConnection("127.0.0.1", d.port, timeout=10)
        conn.request("GET", "/v1/jobs/%s?wait=30" % quick["id"],
                     headers={"If-None-Match": h["etag"]})   # suspended: quick waits
        time.sleep(0.3)
        t0 = time.time()
        d.signal(signal.SIGTERM)
        r = conn.getresponse()
        check(r.status == 304 and time.time() - t0 < 1, "the long poll is answered at drain")
        conn.close()
        s, h, b = d.http("GET", "/readyz")
        check(s == 503, "readyz during the drain: %d" % s)
        s, h, b = d.http("POST", "/v1/jobs", req(ms=1))
        check(s == 503 and "retry-after" in h, s)
        rc = d.wait_exit(10)
        check(rc == 0, "exit status %d" % rc)
        check(time.time() - t0 < 4, "drain took too long")
        d.start()   # both come back and finish
        check(d.wait_status(long_job["id"])["status"] == "successful")
        check(d.wait_status(quick["id"])["status"] == "successful")
    finally:
        d.close()


def test_second_signal_exits_at_once_and_the_store_survives():
    d = Daemon(FAKE, args=["--workers", "1", "--drain-timeout", "30"]).start()
    try:
        j = d.submit(req(tasks=1, ms=3000))
        d.wait_status(j["id"], ("running",))
        d.signal(signal.SIGTERM)
        # the second signal only after the first was taken: two signals
        # sent back to back may merge into one while pending (and do under
        # ThreadSanitizer, which defers delivery)
        check(d.wait_for_log("draining", timeout=10), "no draining line after SIGTERM")
        d.signal(signal.SIGTERM)
        rc = d.wait_exit(5)
        check(rc != 0, rc)
        d.start()
        check(d.wait_status(j["id"])["status"] == "successful")
    finally:
        d.close()


def test_shared_daemon_exits_cleanly():
    """Last: SIGTERM exits 0, and sanitizer builds report nothing."""
    check_clean_sigterm_exit(D)


TESTS = [test_submit_poll_result, test_cache_hit_returns_the_successful_job,
         test_cache_serves_only_this_engines_results,
         test_idempotency_key_returns_the_same_job, test_bad_request_is_400_with_pointers,
         test_missing_or_wrong_token_is_401, test_body_too_large_is_413,
         test_wrong_content_type_is_415, test_unknown_and_malformed_ids_are_404,
         test_result_of_running_job_is_409, test_failed_job_serves_its_problem,
         test_cancel_stops_a_running_job_within_a_second, test_etag_gives_304,
         test_long_poll_returns_on_change_and_at_the_deadline,
         test_sse_streams_progress_then_end,
         test_many_streams_and_long_polls_at_once,
         test_list_is_newest_first_and_paged, test_validate_preset_health_metrics_openapi,
         test_queue_full_is_429_with_retry_after, test_small_job_is_not_starved_by_a_big_sweep,
         test_sigkill_and_restart_completes_every_accepted_job, test_sigterm_drains_and_exits_0,
         test_second_signal_exits_at_once_and_the_store_survives,
         test_shared_daemon_exits_cleanly]


def main():
    global D
    D = Daemon(FAKE, args=["--workers", "2"], token=TOKEN)
    return run_with_daemon(TESTS, D)


if __name__ == "__main__":
    sys.exit(main())
