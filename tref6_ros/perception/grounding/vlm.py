"""VLM backends behind one small interface, and the two-phase description of a demonstration.

:func:`describe` draws the two images of the paper's query (trajectory on the start image;
projected influence point), asks the chosen backend for the task label (phase 1) and for the
influence-feature and interaction descriptions (phase 2), and returns them with the images.

Backends (``vlm=`` parameter, default from ``config/grounding.yaml``):

- ``"offline"``: :class:`~tref6_ros.perception.grounding.offline_vlm.OfflineVLM`, a stand-in
  for a VLM that names the segment under the projected point by colour and shape;
- ``"openai"``: :class:`OpenAIVLM`, any OpenAI-compatible chat-completions endpoint with image
  input (GPT-4o as in the paper, vLLM, Ollama...) through the official ``openai`` client.
"""

from __future__ import annotations

import base64
import logging
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import cv2
import numpy as np

from tref6_ros import secrets
from tref6_ros.perception.depth import to_metres
from tref6_ros.perception.grounding import overlays
from tref6_ros.perception.grounding.config import build, section
from tref6_ros.perception.grounding.prompts import (
    Prompts,
    query_feature_phrases,
    query_task_label,
)

if TYPE_CHECKING:
    from tref6_ros.perception.camera import PinholeCamera

_LOG = logging.getLogger(__name__)
ENV_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class VLMRequestError(RuntimeError):
    """A request to the VLM endpoint failed; the text names the client's error, key scrubbed."""


@dataclass
class VLMRequest:
    """Everything a backend may look at for one demonstration.

    Attributes
    ----------
    rgb : (H, W, 3) uint8 start-state image.
    camera : the camera that took it (pose in the base frame).
    trajectory : (N, 3) demonstrated end-effector positions in the base frame, metres.
    influence_point : (3,) inferred influence point in the base frame, metres.
    depth : (H, W) float32 metres with NaN, or None (only the offline backend reads it).
    trajectory_image, point_image : the two overlays sent in phase 1 and phase 2.
    """

    rgb: np.ndarray
    camera: PinholeCamera
    trajectory: np.ndarray
    influence_point: np.ndarray
    depth: np.ndarray | None
    trajectory_image: np.ndarray
    point_image: np.ndarray


@dataclass
class Descriptions:
    """Result of the two-phase query: the label, the two descriptions and the images sent."""

    task_label: str
    feature: str
    interaction: str
    backend: str
    trajectory_image: np.ndarray = field(repr=False)
    point_image: np.ndarray = field(repr=False)

    def features(self) -> dict[str, str]:
        """The words a skill keeps: ``{"task_label", "feature", "interaction"}``."""
        return {"task_label": self.task_label, "feature": self.feature,
                "interaction": self.interaction}


class VLM(Protocol):
    """A VLM backend: phase 1 (task label) and phase 2 (feature, interaction phrases)."""

    name: str

    def task_label(self, request: VLMRequest) -> str:
        """Phase 1: a short task label for the demonstration."""
        ...

    def feature_phrases(self, request: VLMRequest, task_label: str) -> tuple[str, str]:
        """Phase 2: (influence-feature description, grasp/interaction description)."""
        ...


def png_data_url(image: np.ndarray) -> str:
    """An RGB (H, W, 3) uint8 image as a ``data:image/png;base64,...`` URL."""
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(f"expected an (H, W, 3) uint8 RGB image, got {image.dtype} {image.shape}")
    ok, png = cv2.imencode(".png", cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    if not ok:
        raise ValueError("PNG encoding of the image failed")
    return "data:image/png;base64," + base64.b64encode(png.tobytes()).decode("ascii")


def key_env_names(value: str) -> list[str]:
    """The environment variable names in ``value``, comma-separated (``vlm_api_key_env``).

    Raises
    ------
    ValueError
        If an entry is not a variable name; the value is not repeated, since a key put into
        the parameter by mistake must not reach the log.
    """
    names = [n.strip() for n in str(value).split(",") if n.strip()]
    if not names or not all(ENV_NAME.fullmatch(n) for n in names):
        raise ValueError(
            "vlm_api_key_env must hold environment variable NAMES, comma-separated (value not "
            "shown: it may be a key; the key belongs in the variable, never in a parameter)"
        )
    return names


def register_keys(env_names: str | Sequence[str]) -> None:
    """Register the value of each set variable of ``env_names`` as a secret
    (:func:`tref6_ros.secrets.register`): no text the package logs, publishes or returns shows
    it from now on.
    """
    names = [env_names] if isinstance(env_names, str) else list(env_names)
    for name in names:
        secrets.register(os.environ.get(name, ""))


def _api_key(env_names: str | Sequence[str]) -> str:
    """The key from the first set variable of ``env_names``, registered as a secret."""
    names = [env_names] if isinstance(env_names, str) else list(env_names)
    for name in names:
        value = os.environ.get(name, "")
        if value:
            secrets.register(value)
            return value
    raise ValueError(
        f"no VLM API key: set one of the environment variables {', '.join(names)} "
        "(any non-empty value for a local server that checks no key)"
    )


class OpenAIVLM:
    """OpenAI-compatible chat-completions backend (official ``openai`` client).

    Parameters
    ----------
    base_url, model : endpoint (e.g. ``https://api.openai.com/v1``, ``http://localhost:11434/v1``)
        and model name (e.g. ``gpt-4o``).
    timeout_s : per-request timeout in seconds.
    api_key_env : name(s) of the environment variable(s) holding the key, tried in order.
    max_retries : transport-level retries of the client (the malformed-answer retry is separate).
    max_tokens, temperature : sampling parameters of each request.
    prompts : prompt texts; defaults to ``config/prompts.yaml``.
    """

    name = "openai"

    def __init__(
        self,
        base_url: str,
        model: str,
        timeout_s: float = 60.0,
        api_key_env: str | Sequence[str] = ("TREF6_VLM_API_KEY", "OPENAI_API_KEY"),
        max_retries: int = 2,
        max_tokens: int = 300,
        temperature: float = 0.0,
        prompts: Prompts | None = None,
    ) -> None:
        import openai

        if not base_url or not model:
            raise ValueError("the openai VLM backend needs a base_url and a model")
        if timeout_s <= 0:
            raise ValueError(f"timeout_s must be positive, got {timeout_s}")
        self.base_url, self.model = str(base_url), str(model)
        self.max_tokens, self.temperature = int(max_tokens), float(temperature)
        self.prompts = prompts or Prompts.load()
        self._client = openai.OpenAI(
            api_key=_api_key(api_key_env),
            base_url=self.base_url,
            timeout=float(timeout_s),
            max_retries=int(max_retries),
        )

    def __repr__(self) -> str:
        return f"OpenAIVLM(base_url={self.base_url!r}, model={self.model!r})"

    def chat(self, messages: list[dict[str, Any]]) -> str:
        """Send one chat-completions request and return the assistant's text ('' if none).

        Raises
        ------
        VLMRequestError
            When the request fails (HTTP error, timeout, transport); its text is scrubbed of
            the key (an endpoint may echo it: "Incorrect API key provided: sk-...").
        """
        _LOG.info(
            "VLM request to %s (model %s, %d messages)", self.base_url, self.model, len(messages)
        )
        try:
            completion = self._client.chat.completions.create(
                model=self.model,
                messages=messages,
                max_tokens=self.max_tokens,
                temperature=self.temperature,
            )
        except Exception as exc:  # noqa: BLE001 - every failure of the endpoint, scrubbed
            # from None: the original exception (the key in its body) is not kept.
            raise VLMRequestError(f"{type(exc).__name__}: {secrets.scrub(exc)}") from None
        if not completion.choices:
            return ""
        text = secrets.scrub(completion.choices[0].message.content or "")
        _LOG.info("VLM answer: %r", text)
        return text

    def task_label(self, request: VLMRequest) -> str:
        """Phase 1 through the endpoint, with the trajectory overlay as a PNG data URL."""
        return query_task_label(self.chat, self.prompts, png_data_url(request.trajectory_image))

    def feature_phrases(self, request: VLMRequest, task_label: str) -> tuple[str, str]:
        """Phase 2 through the endpoint, with the influence-point overlay as a PNG data URL."""
        return query_feature_phrases(
            self.chat, self.prompts, png_data_url(request.point_image), task_label
        )


def make_vlm(name: str | None = None, **params: Any) -> VLM:
    """Build the backend ``name`` (default: ``vlm.backend`` in ``config/grounding.yaml``).

    ``params`` override that backend's section of the config.
    """
    cfg = section("vlm")
    name = name or cfg["backend"]
    if name == "openai":
        return build(OpenAIVLM, {**cfg["openai"], **params}, "openai VLM")
    if name == "offline":
        from tref6_ros.perception.grounding.offline_vlm import OfflineVLM

        return build(OfflineVLM, {**cfg["offline"], **params}, "offline VLM")
    raise ValueError(f"unknown VLM backend {name!r} (expected 'offline' or 'openai')")


def describe(
    rgb: np.ndarray,
    camera: PinholeCamera,
    trajectory: np.ndarray,
    influence_point: np.ndarray,
    *,
    depth: np.ndarray | None = None,
    vlm: str | VLM | None = None,
    save_dir: str | Path | None = None,
    **params: Any,
) -> Descriptions:
    """Run the two-phase query for one demonstration.

    Parameters
    ----------
    rgb : (H, W, 3) uint8 start-state image.
    camera : the camera that took ``rgb``.
    trajectory : (N, 3) demonstrated end-effector positions in the base frame, metres.
    influence_point : (3,) inferred influence point in the base frame, metres.
    depth : depth image aligned with ``rgb`` (metres with NaN or 16UC1 millimetres); the
        offline backend needs it, the openai backend ignores it.
    vlm : backend name or instance; ``params`` go to :func:`make_vlm`.
    save_dir : if given, the two images sent are also written there as
        ``vlm_trajectory.png`` and ``vlm_influence_point.png``.

    Raises
    ------
    ValueError
        Bad trajectory or point (including a point behind the camera or outside the image),
        a backend error, or answers that stay malformed after the retry.
    """
    backend = vlm if (vlm is not None and not isinstance(vlm, str)) else make_vlm(vlm, **params)
    trajectory = np.asarray(trajectory, dtype=float)
    if trajectory.ndim != 2 or trajectory.shape[1] != 3 or len(trajectory) < 2:
        raise ValueError(f"trajectory must be (N >= 2, 3) positions, got shape {trajectory.shape}")
    if not np.all(np.isfinite(trajectory)):
        raise ValueError("trajectory contains NaN or inf")
    point = np.asarray(influence_point, dtype=float).reshape(-1)
    request = VLMRequest(
        rgb=rgb,
        camera=camera,
        trajectory=trajectory,
        influence_point=point,
        depth=None if depth is None else to_metres(depth),
        trajectory_image=overlays.draw_trajectory(rgb, camera, trajectory),
        point_image=overlays.draw_influence_point(rgb, camera, point),
    )
    if save_dir is not None:
        overlays.save_png(Path(save_dir) / "vlm_trajectory.png", request.trajectory_image)
        overlays.save_png(Path(save_dir) / "vlm_influence_point.png", request.point_image)
    label = backend.task_label(request)
    feature, interaction = backend.feature_phrases(request, label)
    _LOG.info(
        "grounding (%s): task %r, feature %r, interaction %r",
        backend.name,
        label,
        feature,
        interaction,
    )
    return Descriptions(
        label, feature, interaction, backend.name, request.trajectory_image, request.point_image
    )
