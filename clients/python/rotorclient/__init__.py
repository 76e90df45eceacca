"""rotorclient: Python client of rotord, the rotor dynamics simulation service.

Standard library only (Python 3.9+); plots need matplotlib.  Use it with
``PYTHONPATH=clients/python`` from the repository root::

    from rotorclient import Client, BadRequest
    c = Client("http://127.0.0.1:8080")            # token: $ROTORD_TOKEN
    job = c.submit({"analysis": "response", "speed": 2400, "attitude": "pitch",
                    "G": 5, "rub": {"disk1": True, "disk2": True}})
    c.wait(job["id"])
    result = c.result(job["id"])

and on the command line: ``python3 -m rotorclient --help``.
"""
from .client import Client, Event
from .errors import (BadRequest, Conflict, ConnectionFailed, NotFound, PayloadTooLarge,
                     QueueFull, RotordError, RunFailed, ServerError, Unauthorized)

__all__ = ["Client", "Event", "RotordError", "BadRequest", "Unauthorized", "NotFound",
           "Conflict", "PayloadTooLarge", "RunFailed", "QueueFull", "ServerError",
           "ConnectionFailed"]
__version__ = "1.0.0"
