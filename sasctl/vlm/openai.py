"""An OpenAI-compatible endpoint (vLLM, llama.cpp's server, LM Studio): `/v1/chat/completions`.

The same seam as Ollama: one non-streaming chat turn, the image as a `data:` URL content
part, the reply schema as `response_format: json_schema` (falling back to `json_object` on a
server that rejects it). The wire layer (retries, errors, timeouts) is the Ollama client's.
Such servers report token counts (`usage`) but no durations, so queueing at the server is
unknown and reported as 0.
"""

from __future__ import annotations

import base64
from collections.abc import Mapping
from typing import Any

from sasctl.errors import opt
from sasctl.vlm.errors import VlmError
from sasctl.vlm.ollama import OllamaBackend
from sasctl.vlm.types import VlmReply

# Ollama option names -> OpenAI request fields.
OPTION_FIELDS = {"temperature": "temperature", "seed": "seed", "num_predict": "max_tokens"}


def _rejects_schema(reply: tuple[int, bytes]) -> bool:
    status, raw = reply
    return status in (400, 422, 500) and b"response_format" in raw.lower()


class OpenAIBackend(OllamaBackend):
    """A VlmBackend speaking the OpenAI chat-completions API at `base_url` for one model."""

    server = "OpenAI-compatible server"
    hint = f"is the server (vLLM, llama.cpp, LM Studio) running there? ({opt('vlm')} openai://host:port/model)"

    def request_body(
        self,
        messages: list[dict[str, Any]],
        images: list[bytes],
        options: dict[str, Any],
        schema: Mapping[str, Any] | None = None,
    ) -> dict[str, Any]:
        """The exact /v1/chat/completions body: the image is a data-URL part of the last turn."""
        msgs: list[dict[str, Any]] = [dict(m) for m in messages]
        if images and self.vision:
            last = max(i for i, m in enumerate(msgs) if m.get("role") == "user")
            parts: list[dict[str, Any]] = [{"type": "text", "text": msgs[last].get("content", "")}]
            parts += [
                {
                    "type": "image_url",
                    "image_url": {
                        "url": "data:image/jpeg;base64," + base64.b64encode(img).decode()
                    },
                }
                for img in images
            ]
            msgs[last]["content"] = parts
        body: dict[str, Any] = {"model": self.model, "messages": msgs, "stream": False}
        body |= {OPTION_FIELDS[k]: v for k, v in options.items() if k in OPTION_FIELDS}
        if schema is not None and self.schema_format:
            body["response_format"] = {
                "type": "json_schema",
                "json_schema": {"name": "reply", "schema": dict(schema)},
            }
        else:
            body["response_format"] = {"type": "json_object"}
        return body

    def rejects_schema(self, reply: tuple[int, bytes]) -> bool:
        """The server refused `response_format: json_schema`."""
        return _rejects_schema(reply)

    def chat(
        self,
        messages: list[dict[str, Any]],
        images: list[bytes],
        options: dict[str, Any],
        schema: Mapping[str, Any] | None = None,
    ) -> VlmReply:
        """One chat completion; the reply text and the server's token counts."""
        path = "/v1/chat/completions"
        body = self._check(self._post_chat(path, messages, images, options, schema))
        choices = body.get("choices")
        first = choices[0] if isinstance(choices, list) and choices else None
        msg = first.get("message") if isinstance(first, dict) else None
        content = msg.get("content") if isinstance(msg, dict) else None
        if not isinstance(content, str):
            raise VlmError(
                f"{self.server} at {self.base_url} sent a reply with no choices[0].message.content"
            )
        raw_usage = body.get("usage")
        usage: dict[str, Any] = raw_usage if isinstance(raw_usage, dict) else {}
        timing: dict[str, Any] = {
            ours: usage[theirs]
            for ours, theirs in (
                ("prompt_eval_count", "prompt_tokens"),
                ("eval_count", "completion_tokens"),
            )
            if isinstance(usage.get(theirs), int)
        }
        if isinstance(first, dict) and isinstance(first.get("finish_reason"), str):
            timing["done_reason"] = first["finish_reason"]
        model = body.get("model") if isinstance(body.get("model"), str) else self.model
        return VlmReply(text=content, model=str(model), timing=timing, queue_ms=0.0)

    def preflight(self) -> dict[str, Any]:
        """Check the server answers and serves the model; return startup provenance."""
        listed = self._check(self._send("GET", "/v1/models")).get("data")
        ids = (
            [m.get("id") for m in listed if isinstance(m, dict)] if isinstance(listed, list) else []
        )
        # llama.cpp serves one model whatever the request names; others must list it.
        if ids and self.model not in ids and len(ids) > 1:
            raise VlmError(
                f"model {self.model!r} is not served by {self.base_url} "
                f"(it serves {', '.join(str(i) for i in ids)})"
            )
        return {
            "vlm_model": self.model,
            "ollama_version": None,
            "vlm_model_digest": None,
            "vlm_quantization": None,
        }
