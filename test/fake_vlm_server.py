"""A local OpenAI-compatible chat-completions server for the VLM tests.

Listens on 127.0.0.1 on a free port in a background thread, answers
``POST /v1/chat/completions`` with the next scripted answer (a proper ``chat.completion``
JSON object), and records every request (path, headers, JSON body) for the test to inspect.
A scripted :class:`Failure` instead answers with an HTTP error whose body may echo the key
sent (as real endpoints do: "Incorrect API key provided: sk-..."), after an optional delay.
With ``hang`` set, a request is recorded and then left unanswered until the server closes (a
VLM endpoint that never replies).
"""

from __future__ import annotations

import json
import threading
import time
from collections import deque
from dataclasses import dataclass
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer


@dataclass
class Failure:
    """A scripted error answer: HTTP ``status`` with ``message`` (``{key}``: the key sent in
    the Authorization header), after ``delay`` s."""

    status: int
    message: str
    delay: float = 0.0


class FakeVLMServer:
    """Scripted chat-completions endpoint; use as a context manager."""

    def __init__(self, answers: list[str] | None = None, hang: bool = False) -> None:
        self.answers: deque[str | Failure] = deque(answers or [])
        self.requests: list[dict] = []
        self.hang = hang
        self._closed = threading.Event()
        self._lock = threading.Lock()
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args):  # keep the test output quiet
                pass

            def _reply(self, status: int, payload: dict) -> None:
                body = json.dumps(payload).encode()
                self.send_response(status)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)

            def do_POST(self):
                length = int(self.headers.get("Content-Length", 0))
                body = json.loads(self.rfile.read(length) or b"{}")
                with server._lock:
                    server.requests.append(
                        {
                            "path": self.path,
                            "body": body,
                            "headers": {k.lower(): v for k, v in self.headers.items()},
                        }
                    )
                    answer = server.answers.popleft() if server.answers else None
                if server.hang:
                    server._closed.wait(300.0)
                    return
                if self.path.rstrip("/") != "/v1/chat/completions":
                    self._reply(404, {"error": {"message": f"no route {self.path}"}})
                    return
                if answer is None:
                    self._reply(500, {"error": {"message": "no scripted answer left"}})
                    return
                if isinstance(answer, Failure):
                    time.sleep(answer.delay)
                    key = self.headers.get("Authorization", "").removeprefix("Bearer ")
                    self._reply(answer.status, {"error": {
                        "message": answer.message.format(key=key), "type": "fake_error"}})
                    return
                self._reply(
                    200,
                    {
                        "id": f"chatcmpl-{len(server.requests)}",
                        "object": "chat.completion",
                        "created": int(time.time()),
                        "model": body.get("model", "fake"),
                        "choices": [
                            {
                                "index": 0,
                                "finish_reason": "stop",
                                "message": {"role": "assistant", "content": answer},
                            }
                        ],
                        "usage": {"prompt_tokens": 10, "completion_tokens": 5, "total_tokens": 15},
                    },
                )

        self._httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self._thread = threading.Thread(target=self._httpd.serve_forever, daemon=True)

    @property
    def base_url(self) -> str:
        """The ``/v1`` base URL the openai client is pointed at."""
        host, port = self._httpd.server_address[:2]
        return f"http://{host}:{port}/v1"

    def __enter__(self) -> FakeVLMServer:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._closed.set()
        self._httpd.shutdown()
        self._httpd.server_close()
        self._thread.join(timeout=5)
