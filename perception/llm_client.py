"""A minimal client of OpenAI-compatible ``/chat/completions`` endpoints, on the standard library.

One request, one timeout, one error type whose message is safe to log: it never contains
the API key, request headers or more than a short excerpt of what the server said. Shared by
the knowledge-base producer (perception.knowledge) and the LLM decomposer
(planning.decomposition).
"""

from __future__ import annotations

import json
import socket
import time
import urllib.error
import urllib.request
from dataclasses import dataclass

RESPONSE_FORMATS = ("json_object", "json_schema", "none")
_EXCERPT = 200


class LlmRequestError(RuntimeError):
    """A request that gave no usable answer; the message is one line, free of secrets."""


@dataclass(frozen=True)
class ChatReply:
    content: str
    latency_s: float
    model: str = ""
    completion_tokens: int | None = None


def _redact(text: str, secret: str) -> str:
    text = " ".join(text.split())[:_EXCERPT]
    return text.replace(secret, "***") if secret else text


class ChatClient:
    """POSTs chat requests to ``{base_url}/chat/completions``.

    ``response_format`` says how the JSON schema is sent: ``json_object`` as
    ``{"type": "json_object", "schema": ...}`` (llama-cpp-python's server turns it into a
    grammar), ``json_schema`` as OpenAI's structured outputs, ``none`` not at all.
    """

    def __init__(self, base_url: str, model: str = "", api_key: str = "",
                 timeout_s: float = 20.0, response_format: str = "json_object"):
        if not base_url.startswith(("http://", "https://")):
            raise ValueError(f"base_url must start with http:// or https://, got {base_url!r}")
        if response_format not in RESPONSE_FORMATS:
            raise ValueError(f"response_format must be one of {RESPONSE_FORMATS}")
        if not timeout_s > 0:
            raise ValueError("timeout_s must be > 0")
        self.url = base_url.rstrip("/") + "/chat/completions"
        self.model = model
        self._api_key = api_key
        self.timeout_s = timeout_s
        self.response_format = response_format

    def _format(self, schema: dict, name: str, strict: bool) -> dict | None:
        if self.response_format == "json_object":
            return {"type": "json_object", "schema": schema}
        if self.response_format == "json_schema":
            spec = {"name": name, "schema": schema}
            if strict:
                spec["strict"] = True
            return {"type": "json_schema", "json_schema": spec}
        return None

    def chat(self, messages: list[dict], *, schema: dict | None = None,
             schema_name: str = "answer", strict: bool = False, temperature: float = 0.0,
             max_tokens: int = 400, seed: int | None = None) -> ChatReply:
        body: dict = {"messages": messages, "temperature": temperature, "max_tokens": max_tokens}
        if self.model:
            body["model"] = self.model
        if seed is not None:
            body["seed"] = seed
        if schema is not None and (fmt := self._format(schema, schema_name, strict)) is not None:
            body["response_format"] = fmt
        headers = {"Content-Type": "application/json", "Accept": "application/json"}
        if self._api_key:
            headers["Authorization"] = f"Bearer {self._api_key}"
        request = urllib.request.Request(self.url, data=json.dumps(body).encode("utf-8"),
                                         headers=headers, method="POST")
        started = time.perf_counter()
        try:
            with urllib.request.urlopen(request, timeout=self.timeout_s) as response:
                raw = response.read()
        except urllib.error.HTTPError as error:
            detail = error.read().decode("utf-8", "replace") if error.fp else ""
            raise LlmRequestError(
                f"{self.url} answered HTTP {error.code}: {_redact(detail, self._api_key)}") from None
        except (TimeoutError, socket.timeout):
            raise LlmRequestError(f"no answer from {self.url} within {self.timeout_s:g} s") from None
        except urllib.error.URLError as error:
            reason = error.reason
            if isinstance(reason, (TimeoutError, socket.timeout)):
                raise LlmRequestError(
                    f"no answer from {self.url} within {self.timeout_s:g} s") from None
            raise LlmRequestError(
                f"cannot reach {self.url}: {_redact(str(reason), self._api_key)}") from None
        except (ConnectionError, OSError) as error:
            raise LlmRequestError(
                f"connection to {self.url} failed: {_redact(str(error), self._api_key)}") from None
        latency = time.perf_counter() - started
        try:
            data = json.loads(raw)
            message = data["choices"][0]["message"]
            content = message.get("content") or ""
        except (ValueError, KeyError, IndexError, TypeError, AttributeError):
            raise LlmRequestError(
                f"{self.url} answered something that is not a chat completion: "
                f"{_redact(raw.decode('utf-8', 'replace'), self._api_key)}") from None
        usage = data.get("usage") or {}
        return ChatReply(str(content), latency, str(data.get("model", "")),
                         usage.get("completion_tokens"))
