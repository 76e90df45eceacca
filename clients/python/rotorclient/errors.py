"""Exceptions raised by rotorclient.

Every answer of rotord that is an error carries a problem document (RFC 9457,
``application/problem+json``); the exception keeps it whole in ``.problem``
and exposes its common members.  The class says what happened::

    RotordError              any error answer (base class)
    +-- BadRequest           400: .errors lists [{"pointer", "message"}]
    +-- Unauthorized         401: missing or wrong bearer token
    +-- NotFound             404: unknown job or path
    +-- Conflict             409: the result is not there yet
    +-- PayloadTooLarge      413: request body over 1 MiB
    +-- RunFailed            422: the job failed; .problem is the failure
    +-- QueueFull            429 or 503: come back in .retry_after seconds
    +-- ServerError          500 and other 5xx
    +-- ConnectionFailed     no answer at all (daemon down, refused, reset)
"""


class RotordError(Exception):
    """An error answer from rotord.

    Attributes: ``status`` (HTTP status, 0 when there was no answer),
    ``problem`` (the problem document as a dict, possibly empty), ``title``
    and ``detail`` (from the problem document).
    """

    def __init__(self, status, problem=None, message=None):
        self.status = status
        self.problem = problem if isinstance(problem, dict) else {}
        self.title = self.problem.get("title", "")
        self.detail = self.problem.get("detail", "")
        if message is None:
            message = "%d %s" % (status, self.title or "error")
            if self.detail:
                message += ": " + self.detail
        super().__init__(message)


class BadRequest(RotordError):
    """400: the request document is invalid.

    ``errors`` is the list of ``{"pointer": "/G", "message": "..."}`` naming
    every bad field by JSON pointer.
    """

    def __init__(self, status, problem=None, message=None):
        super().__init__(status, problem, message)
        self.errors = list(self.problem.get("errors", []))

    def __str__(self):
        text = super().__str__()
        for e in self.errors:
            text += "\n  %s: %s" % (e.get("pointer") or "(document)", e.get("message"))
        return text


class Unauthorized(RotordError):
    """401: a valid bearer token is required (set ROTORD_TOKEN)."""


class NotFound(RotordError):
    """404: no such job or resource."""


class Conflict(RotordError):
    """409: the job has not finished, so there is no result yet."""


class PayloadTooLarge(RotordError):
    """413: the request body is larger than the daemon accepts."""


class RunFailed(RotordError):
    """422 (or the status of a failed job's problem): the run failed.

    ``problem`` holds core's diagnosis: ``detail``, ``cause`` (``diverged``,
    ``newton-not-converged``, ...), ``where``, ``t``, ``speed``.
    """


class QueueFull(RotordError):
    """429 or 503: the queue is full or the daemon is draining.

    ``retry_after`` is the delay in seconds the daemon asked for.
    """

    def __init__(self, status, problem=None, message=None, retry_after=1.0):
        super().__init__(status, problem, message)
        self.retry_after = retry_after


class ServerError(RotordError):
    """500 or another 5xx answer: an internal error of the daemon."""


class ConnectionFailed(RotordError, ConnectionError):
    """The daemon did not answer (not running, refused, reset, timed out)."""

    def __init__(self, url, cause):
        super().__init__(0, {}, "cannot reach rotord at %s: %s" % (url, cause))
        self.cause = cause


_BY_STATUS = {400: BadRequest, 401: Unauthorized, 404: NotFound, 409: Conflict,
              413: PayloadTooLarge, 422: RunFailed}


def error_for(status, problem, retry_after=None):
    """The exception instance for an error answer with this status."""
    if status in (429, 503):
        return QueueFull(status, problem, retry_after=retry_after if retry_after else 1.0)
    cls = _BY_STATUS.get(status)
    if cls is None:
        cls = ServerError if status >= 500 else RotordError
    return cls(status, problem)
