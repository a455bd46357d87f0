"""The two-phase VLM query: answer parsing and the openai backend against a local endpoint."""

from __future__ import annotations

import base64
import logging

import cv2
import numpy as np
import pytest
from fake_vlm_server import Failure, FakeVLMServer

from tref6_ros.perception.camera import REALSENSE_D435
from tref6_ros.perception.grounding.prompts import (
    Prompts,
    VLMAnswerError,
    parse_feature_phrases,
    parse_task_label,
)
from tref6_ros.perception.grounding.vlm import (
    OpenAIVLM,
    VLMRequestError,
    describe,
    png_data_url,
)

SECRET = "sk-test-9f8e7d6c5b4a-never-log-me"
KEY_ENV = "TREF6_TEST_VLM_KEY"


def _camera():
    # Optical frame 1 m above the base origin, looking straight down.
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = [0.0, 0.0, 1.0]
    return REALSENSE_D435.at(T)


def _scene():
    rng = np.random.default_rng(3)
    rgb = rng.integers(0, 255, size=(480, 640, 3), dtype=np.uint8)
    s = np.linspace(0.0, 1.0, 40)[:, None]
    trajectory = np.hstack([0.2 * s - 0.1, 0.1 * np.sin(3 * s), 0.3 + 0.1 * s])
    return rgb, trajectory, np.array([0.05, 0.02, 0.25])


def _decode(url: str) -> np.ndarray:
    prefix = "data:image/png;base64,"
    assert url.startswith(prefix)
    png = np.frombuffer(base64.b64decode(url[len(prefix) :]), dtype=np.uint8)
    return cv2.cvtColor(cv2.imdecode(png, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)


def _run(server, monkeypatch, **kw):
    monkeypatch.setenv(KEY_ENV, SECRET)
    rgb, trajectory, point = _scene()
    return describe(
        rgb,
        _camera(),
        trajectory,
        point,
        vlm="openai",
        base_url=server.base_url,
        model="fake-vision-model",
        api_key_env=KEY_ENV,
        timeout_s=10.0,
        max_retries=0,
        **kw,
    )


# --------------------------------------------------------------------------- parsing


@pytest.mark.parametrize(
    "answer, label",
    [
        ("Open cabinet door", "Open cabinet door"),
        ('Task label: "Drop object onto rod."', "Drop object onto rod"),
        ("**Wipe stain off whiteboard**", "Wipe stain off whiteboard"),
        (
            "Sure.\nTask label: slide object along surface\nThat is all.",
            "slide object along surface",
        ),
    ],
)
def test_task_label_parsing_accepts_common_forms(answer, label):
    assert parse_task_label(answer) == label


@pytest.mark.parametrize(
    "answer",
    [
        "",
        "   ",
        "The robot appears to be doing something.\nIt moves left.",
        " ".join(["word"] * 20),
        "12345",
    ],
)
def test_task_label_parsing_rejects_malformed(answer):
    assert parse_task_label(answer) is None


@pytest.mark.parametrize(
    "answer",
    [
        "(1) thin blue seam\n(2) little metal door handle",
        "1. thin blue seam.\n2. little metal door handle.",
        '```json\n{"influence_feature": "thin blue seam",\n'
        ' "interaction": "little metal door handle"}\n```',
        "Influence point: thin blue seam\nGrasp location: little metal door handle",
        "thin blue seam\nlittle metal door handle",
        "Fine-grained description:\n- (1) thin blue seam\n- (2) little metal door handle",
    ],
)
def test_feature_parsing_accepts_common_forms(answer):
    assert parse_feature_phrases(answer) == ("thin blue seam", "little metal door handle")


def test_feature_parsing_keeps_long_paper_style_sentences():
    answer = (
        "(1) The projected point corresponds to the vertical seam between the cabinet door "
        "and the frame, near the edge where the door can be pulled open.\n"
        "(2) The robot should grasp the small metal door handle located along the seam."
    )
    feature, interaction = parse_feature_phrases(answer)
    assert feature.startswith("The projected point corresponds to the vertical seam")
    assert interaction.endswith("located along the seam")


@pytest.mark.parametrize(
    "answer",
    [
        "",
        "only one phrase",
        "(1) thin blue seam",
        "a\nb\nc",
        '{"feature": "x"}',
    ],
)
def test_feature_parsing_rejects_malformed(answer):
    assert parse_feature_phrases(answer) is None


def test_prompts_come_from_config_with_label_placeholder():
    prompts = Prompts.load()
    assert "motion understanding expert" in prompts.phase1.system
    assert "The task is {task_label}" in prompts.phase2.user
    assert prompts.phase1.stricter and prompts.phase2.stricter


def test_prompts_file_without_placeholder_is_rejected(tmp_path):
    bad = tmp_path / "prompts.yaml"
    bad.write_text(
        "phase1: {system: a, user: b, stricter: c}\n"
        "phase2: {system: a, user: no placeholder, stricter: c}\n"
    )
    with pytest.raises(ValueError, match="task_label"):
        Prompts.load(bad)


# --------------------------------------------------------------------------- openai backend


def test_openai_round_trip_sends_config_prompts_and_png_images(monkeypatch):
    prompts = Prompts.load()
    with FakeVLMServer(
        ["Drop object onto rod", "(1) vertical thin red pin\n(2) red cube"]
    ) as server:
        result = _run(server, monkeypatch)
    assert (result.task_label, result.feature, result.interaction) == (
        "Drop object onto rod",
        "vertical thin red pin",
        "red cube",
    )
    assert result.backend == "openai"
    assert len(server.requests) == 2
    first, second = (r["body"] for r in server.requests)
    assert all(r["path"] == "/v1/chat/completions" for r in server.requests)
    assert first["model"] == "fake-vision-model"
    assert server.requests[0]["headers"]["authorization"] == f"Bearer {SECRET}"

    assert first["messages"][0] == {"role": "system", "content": prompts.phase1.system}
    text, image = first["messages"][1]["content"]
    assert text == {"type": "text", "text": prompts.phase1.user}
    sent = _decode(image["image_url"]["url"])
    np.testing.assert_array_equal(sent, result.trajectory_image)

    assert second["messages"][0]["content"] == prompts.phase2.system
    text, image = second["messages"][1]["content"]
    assert text["text"] == prompts.phase2.user.replace("{task_label}", "Drop object onto rod")
    np.testing.assert_array_equal(_decode(image["image_url"]["url"]), result.point_image)
    # The two overlays differ from the raw image and from each other.
    rgb = _scene()[0]
    assert np.count_nonzero(np.any(result.trajectory_image != rgb, axis=2)) > 200
    assert np.count_nonzero(np.any(result.point_image != rgb, axis=2)) > 50
    assert not np.array_equal(result.trajectory_image, result.point_image)


def test_malformed_answer_is_retried_once_with_stricter_instruction(monkeypatch):
    prompts = Prompts.load()
    rambling = "Let me look.\nThe robot moves an object.\nProbably a drop task."
    with FakeVLMServer(
        [
            rambling,
            "drop object onto rod",
            "The point is on a rod and you grasp a cube.",
            "(1) vertical thin red pin\n(2) red cube",
        ]
    ) as server:
        result = _run(server, monkeypatch)
    assert (result.task_label, result.feature, result.interaction) == (
        "drop object onto rod",
        "vertical thin red pin",
        "red cube",
    )
    assert len(server.requests) == 4
    retry1 = server.requests[1]["body"]["messages"]
    assert retry1[-2] == {"role": "assistant", "content": rambling}
    assert retry1[-1] == {"role": "user", "content": prompts.phase1.stricter}
    retry2 = server.requests[3]["body"]["messages"]
    assert retry2[-1] == {"role": "user", "content": prompts.phase2.stricter}
    # The retry still carries the image of its phase.
    assert retry2[1]["content"][1]["image_url"]["url"].startswith("data:image/png;base64,")


def test_second_malformed_answer_raises(monkeypatch):
    with FakeVLMServer(["a\nb\nc", "still\nnot\nparsable"]) as server:
        with pytest.raises(VLMAnswerError, match="phase 1"):
            _run(server, monkeypatch)
    assert len(server.requests) == 2


def test_api_key_is_never_logged(monkeypatch, caplog):
    caplog.set_level(logging.DEBUG)
    for name in ("openai", "httpx", "httpcore", "tref6_ros"):
        logging.getLogger(name).setLevel(logging.DEBUG)
    monkeypatch.setenv("OPENAI_LOG", "debug")
    with FakeVLMServer(
        ["Open cabinet door", "(1) thin blue seam\n(2) little metal door handle"]
    ) as server:
        result = _run(server, monkeypatch)
        backend = OpenAIVLM(server.base_url, "m", api_key_env=KEY_ENV)
    assert result.feature == "thin blue seam"
    assert "VLM answer" in caplog.text and "127.0.0.1" in caplog.text
    assert SECRET not in caplog.text
    assert SECRET not in repr(backend) and SECRET not in str(vars(backend).get("base_url"))


@pytest.mark.parametrize("failure", [
    Failure(401, "Incorrect API key provided: Bearer {key}"),
    Failure(500, "the upstream rejected key {key}"),
    Failure(408, "timed out serving {key}"),
])
def test_an_error_body_that_echoes_the_key_is_scrubbed_at_the_source(monkeypatch, failure):
    monkeypatch.setenv(KEY_ENV, SECRET)
    with FakeVLMServer([failure, "the key is " + SECRET]) as server:
        backend = OpenAIVLM(server.base_url, "m", api_key_env=KEY_ENV, max_retries=0)
        with pytest.raises(VLMRequestError) as raised:
            backend.chat([{"role": "user", "content": "hi"}])
        answer = backend.chat([{"role": "user", "content": "hi"}])
    text = str(raised.value)
    assert server.requests[0]["headers"]["authorization"] == f"Bearer {SECRET}"  # it was sent
    assert str(failure.status) in text and "[secret]" in text and SECRET not in text
    assert raised.value.__cause__ is None and raised.value.__suppress_context__
    assert answer == "the key is [secret]"  # an answer does not carry it out either


def test_missing_key_names_the_variables(monkeypatch):
    monkeypatch.delenv("TREF6_NO_SUCH_KEY", raising=False)
    with pytest.raises(ValueError, match="TREF6_NO_SUCH_KEY"):
        OpenAIVLM("http://127.0.0.1:9/v1", "m", api_key_env="TREF6_NO_SUCH_KEY")


def test_png_data_url_round_trip_and_bad_image():
    image = np.random.default_rng(0).integers(0, 255, (12, 17, 3), dtype=np.uint8)
    np.testing.assert_array_equal(_decode(png_data_url(image)), image)
    with pytest.raises(ValueError, match="uint8"):
        png_data_url(image.astype(float))


def test_influence_point_outside_image_is_rejected_before_any_request(monkeypatch):
    monkeypatch.setenv(KEY_ENV, SECRET)
    rgb, trajectory, _ = _scene()
    with FakeVLMServer(["x"]) as server, pytest.raises(ValueError, match="outside"):
        describe(
            rgb,
            _camera(),
            trajectory,
            np.array([3.0, 0.0, 0.2]),
            vlm="openai",
            base_url=server.base_url,
            model="m",
            api_key_env=KEY_ENV,
        )
    assert server.requests == []
