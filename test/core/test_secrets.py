"""tref6_ros.secrets: registered values are scrubbed from every text; plain numbers in texts."""

import numpy as np
import pytest

from tref6_ros import secrets
from tref6_ros.jsonable import plain_numbers


@pytest.fixture(autouse=True)
def clean_registry():
    secrets.forget_all()
    yield
    secrets.forget_all()


def test_a_registered_value_is_masked_wherever_it_appears():
    key = "sk-live-0123456789abcdef"
    assert secrets.scrub(f"Incorrect API key provided: Bearer {key}") == (
        f"Incorrect API key provided: Bearer {key}")  # nothing registered yet
    secrets.register(key)
    text = f"401 Incorrect API key provided: Bearer {key}; again {key}"
    assert secrets.scrub(text) == (
        "401 Incorrect API key provided: Bearer [secret]; again [secret]")
    # URL-encoded, as a query string or a form body would carry it
    secrets.register("key/with+chars=")
    assert secrets.scrub("GET /v1?key=key%2Fwith%2Bchars%3D") == "GET /v1?key=[secret]"
    # Any object's text: exceptions too
    assert secrets.scrub(RuntimeError(f"boom {key}")) == "boom [secret]"


def test_the_longest_registered_value_wins_and_short_values_are_not_registered():
    secrets.register("abcd1234")
    secrets.register("abcd1234-and-more")
    assert secrets.scrub("x abcd1234-and-more y abcd1234") == "x [secret] y [secret]"
    secrets.register("x")  # a stand-in key of a local server: masking it would garble texts
    secrets.register("")
    secrets.register(None)
    assert secrets.scrub("x marks the spot") == "x marks the spot"


def test_scrub_value_walks_mappings_and_lists():
    secrets.register("hunter2-secret")
    report = {"message": "key hunter2-secret refused", "errors": 3,
              "last": ["ok", ("hunter2-secret", 1.5)], "hunter2-secret": None}
    assert secrets.scrub_value(report) == {
        "message": "key [secret] refused", "errors": 3,
        "last": ["ok", ["[secret]", 1.5]], "[secret]": None}


def test_plain_numbers_turns_numpy_reprs_into_numbers():
    text = f"origin {[np.float64(-0.8), np.float32(1.5)]} index {(np.int64(3),)} ok {[np.True_]}"
    assert "np." in text
    assert plain_numbers(text) == "origin [-0.8, 1.5] index (3,) ok [True]"
    assert plain_numbers("np.float64 is a type; f(2)") == "np.float64 is a type; f(2)"
