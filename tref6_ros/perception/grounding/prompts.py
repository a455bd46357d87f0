"""The paper's two-phase VLM query: prompt texts from ``config/prompts.yaml`` and answer parsing.

Phase 1 sends the start image with the demonstration trajectory drawn on it and asks for a task
label; phase 2 sends the image with the projected influence point and the label and asks for two
phrases, the influence-feature description and the grasp/interaction description (TReF-6,
Appendix "Prompt to VLM"). An answer that cannot be parsed is asked again once, in the same
conversation, with the stricter instruction from the config; a second failure raises
:class:`VLMAnswerError`.
"""

from __future__ import annotations

import json
import logging
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tref6_ros.perception.grounding.config import load_yaml

_LOG = logging.getLogger(__name__)

#: A chat function: OpenAI-style messages in, the assistant's text out.
ChatFn = Callable[[list[dict[str, Any]]], str]


class VLMAnswerError(ValueError):
    """The VLM's answer could not be parsed, even after the stricter retry."""


@dataclass(frozen=True)
class PhasePrompt:
    """System text, user text (may hold ``{task_label}``) and stricter retry text of one phase."""

    system: str
    user: str
    stricter: str


@dataclass(frozen=True)
class Prompts:
    """Both phases' prompts and the parser's limits."""

    phase1: PhasePrompt
    phase2: PhasePrompt
    max_label_words: int = 12
    max_phrase_words: int = 40

    @classmethod
    def load(cls, path: str | Path = "prompts.yaml") -> Prompts:
        """Read the prompts file (a bare name is looked up in the config directory)."""
        data = load_yaml(path)
        try:
            phases = [
                PhasePrompt(**{k: str(data[p][k]).strip() for k in ("system", "user", "stricter")})
                for p in ("phase1", "phase2")
            ]
        except KeyError as err:
            raise ValueError(f"prompts file {path}: missing key {err}") from err
        if "{task_label}" not in phases[1].user:
            raise ValueError(f"prompts file {path}: phase2.user must contain {{task_label}}")
        limits = data.get("parsing", {})
        return cls(
            phases[0],
            phases[1],
            int(limits.get("max_label_words", 12)),
            int(limits.get("max_phrase_words", 40)),
        )


_FENCE = re.compile(r"^```[a-zA-Z]*\s*|\s*```$")
_BULLET = re.compile(r"^\s*(?:[-*\u2022]\s*)?(?:\(?\s*([12])\s*[).:]|([12])\s*-)\s*")
_LABELLED = re.compile(
    r"^\s*[-*]?\s*\**\s*(task label|influence[^:]*|feature[^:]*|grasp[^:]*|"
    r"interaction[^:]*|fine-grained description)\s*\**\s*:\s*",
    re.IGNORECASE,
)
_FEATURE_KEYS = ("influence_feature", "feature", "influence_point", "influence", "description_1")
_INTERACTION_KEYS = ("interaction", "grasp", "grasp_location", "interaction_point", "description_2")


def _clean_phrase(text: str) -> str:
    """Strip quotes, markdown emphasis, surrounding blanks and a trailing full stop."""
    text = text.strip().strip("*").strip()
    text = text.strip("\"'\u201c\u201d\u2018\u2019`").strip()
    return text[:-1].strip() if text.endswith(".") else text


def _lines(answer: str) -> list[str]:
    return [ln.strip() for ln in _FENCE.sub("", answer.strip()).splitlines() if ln.strip()]


def parse_task_label(answer: str, max_words: int = 12) -> str | None:
    """The task label in a phase-1 answer, or None if the answer is malformed.

    Accepted: a single line (optionally ``Task label: ...``, quoted, with a full stop); in a
    longer answer, the one line that carries the ``Task label:`` prefix.
    """
    lines = _lines(answer or "")
    labelled = [ln for ln in lines if ln.lower().lstrip("-* ").startswith("task label")]
    if labelled:
        lines = labelled[:1]
    if len(lines) != 1:
        return None
    label = _clean_phrase(_LABELLED.sub("", lines[0]))
    words = label.split()
    if not words or len(words) > max_words or not re.search(r"[a-zA-Z]", label):
        return None
    return label


def _from_json(answer: str) -> tuple[str, str] | None:
    text = _FENCE.sub("", answer.strip())
    start, end = text.find("{"), text.rfind("}")
    if start < 0 or end <= start:
        return None
    try:
        data = json.loads(text[start : end + 1])
    except json.JSONDecodeError:
        return None
    if not isinstance(data, dict):
        return None
    lowered = {str(k).lower(): v for k, v in data.items()}
    feature = next((lowered[k] for k in _FEATURE_KEYS if k in lowered), None)
    interaction = next((lowered[k] for k in _INTERACTION_KEYS if k in lowered), None)
    if isinstance(feature, str) and isinstance(interaction, str):
        return feature, interaction
    return None


def _from_numbered(answer: str) -> tuple[str, str] | None:
    found: dict[str, str] = {}
    current = None
    for line in _lines(answer):
        match = _BULLET.match(line)
        if match:
            current = match.group(1) or match.group(2)
            found.setdefault(current, "")
            line = line[match.end() :]
        elif current is None:
            continue
        found[current] = (found[current] + " " + line).strip()
    if set(found) == {"1", "2"}:
        return found["1"], found["2"]
    return None


def _from_labelled(answer: str) -> tuple[str, str] | None:
    feature = interaction = None
    for line in _lines(answer):
        match = _LABELLED.match(line)
        if not match:
            continue
        key = match.group(1).lower()
        if key.startswith(("influence", "feature")):
            feature = line[match.end() :]
        elif key.startswith(("grasp", "interaction")):
            interaction = line[match.end() :]
    return (feature, interaction) if feature and interaction else None


def parse_feature_phrases(answer: str, max_words: int = 40) -> tuple[str, str] | None:
    """The (influence-feature, interaction) phrases of a phase-2 answer, or None if malformed.

    Accepted forms, tried in turn: a JSON object (keys such as ``influence_feature`` and
    ``interaction``, possibly in a code fence); numbered items ``(1) ... (2) ...`` / ``1. ...``;
    labelled lines ``Influence point: ... / Grasp location: ...``; exactly two plain lines.
    """
    answer = answer or ""
    lines = _lines(answer)
    plain = (lines[0], lines[1]) if len(lines) == 2 else None
    for candidate in (_from_json(answer), _from_numbered(answer), _from_labelled(answer), plain):
        if candidate is None:
            continue
        phrases = tuple(_clean_phrase(_LABELLED.sub("", p)) for p in candidate)
        if all(0 < len(p.split()) <= max_words for p in phrases):
            return phrases[0], phrases[1]
    return None


def user_message(text: str, image_url: str) -> dict[str, Any]:
    """A chat-completions user message with one text part and one image part."""
    return {
        "role": "user",
        "content": [
            {"type": "text", "text": text},
            {"type": "image_url", "image_url": {"url": image_url}},
        ],
    }


def _ask_with_retry(
    chat: ChatFn,
    phase: PhasePrompt,
    text: str,
    image_url: str,
    parse: Callable[[str], Any],
    what: str,
) -> Any:
    messages = [{"role": "system", "content": phase.system}, user_message(text, image_url)]
    first = chat(messages)
    parsed = parse(first)
    if parsed is not None:
        return parsed
    _LOG.warning("%s: malformed answer %r, asking again with the stricter instruction", what, first)
    messages += [
        {"role": "assistant", "content": first},
        {"role": "user", "content": phase.stricter},
    ]
    second = chat(messages)
    parsed = parse(second)
    if parsed is None:
        raise VLMAnswerError(
            f"{what}: the VLM's answers could not be parsed: {first!r}, then {second!r}"
        )
    return parsed


def query_task_label(chat: ChatFn, prompts: Prompts, trajectory_image_url: str) -> str:
    """Phase 1: the task label for the start image with the trajectory drawn on it."""
    return _ask_with_retry(
        chat,
        prompts.phase1,
        prompts.phase1.user,
        trajectory_image_url,
        lambda a: parse_task_label(a, prompts.max_label_words),
        "phase 1 (task label)",
    )


def query_feature_phrases(
    chat: ChatFn, prompts: Prompts, point_image_url: str, task_label: str
) -> tuple[str, str]:
    """Phase 2: (influence-feature, interaction) phrases for the image with the projected point."""
    text = prompts.phase2.user.replace("{task_label}", task_label)
    return _ask_with_retry(
        chat,
        prompts.phase2,
        text,
        point_image_url,
        lambda a: parse_feature_phrases(a, prompts.max_phrase_words),
        "phase 2 (feature descriptions)",
    )
