"""The params file: round trips, and errors that name the field."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cpgjax import gaits, params
from cpgjax.errors import ParamsError


@pytest.fixture
def good():
    return params.to_dict(gaits.hexapod_gait("forward"))


def test_round_trip_through_a_file(tmp_path):
    config = gaits.hexapod_gait("cw")
    path = tmp_path / "cw.json"
    params.save(config, path)
    back = params.load(path)
    assert back.joints == config.joints and back.T == config.T and back.name == "cw"
    for a, b in zip(back.params, config.params):
        np.testing.assert_array_equal(a, b)
    for a, b in zip(back.init, config.init):
        np.testing.assert_array_equal(a, b)
    assert [p.name for p in tmp_path.iterdir()] == ["cw.json"]  # no temp file left behind


def test_file_has_the_documented_keys_and_units(good):
    assert good["format"] == "cpgjax.params/1"
    assert good["joints"] == ["middle", "left", "right"]
    assert set(good["init"]) == {"phi", "r", "dr", "x", "dx"}
    assert good["T"] == 0.01 and good["a_r"] == 2.0 and good["a_x"] == 2.0
    np.testing.assert_allclose(np.degrees(good["R"]), [12, 40, 40])
    # w[i][j]: influence of j on i -- the seed's w_21 (middle drives left) is w[1][0].
    assert good["w"][1][0] == 0.5 and good["w"][0][1] == 0.0
    assert good["phi"][1][0] == pytest.approx(np.pi / 2)


def _mutate(data, path, value):
    d = json.loads(json.dumps(data))
    target = d
    for key in path[:-1]:
        target = target[key]
    if value is KeyError:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return d


@pytest.mark.parametrize(
    "path,value,message",
    [
        (("format",), "cpgjax.params/3", "field 'format'"),
        (("omega",), [1.0, 2.0], "field 'omega' must be 3, got 2"),
        (("w",), [[0.0] * 3] * 2, "field 'w' must be 3x3, got 2x3"),
        (("phi",), [[0, 0, 0], [0, 0, 0], [0, 0, None]], "field 'phi' has a non-finite value"),
        (("R",), [0.1, -0.2, 0.3], "field 'R' = -0.2 is outside"),
        (("X",), "abc", "field 'X' must be numbers"),
        (("a_r",), 0.0, "field 'a_r' = 0 is outside"),
        (("T",), 10.0, "field 'T' = 10 is outside"),
        (("omega",), [1.0, 2.0, 1e9], "field 'omega' = 1e+09 is outside"),
        (("init", "r"), [0.0, 0.0], "field 'init.r' must be 3, got 2"),
        (("init", "dx"), KeyError, "missing field 'init.dx'"),
        (("init", "speed"), [0, 0, 0], "unknown field 'init.speed'"),
        (("a_x",), KeyError, "missing field 'a_x'"),
        (("gain",), 1.0, "unknown field 'gain'"),
        (("joints",), ["a", "a", "b"], "field 'joints' names 'a' twice"),
        (("joints",), "middle", "field 'joints' must be a list"),
        (("joints",), ["a", "b"], "field 'omega' must be 2, got 3"),
    ],
)
def test_errors_name_the_field(good, path, value, message):
    with pytest.raises(ParamsError, match=message.replace("(", r"\(").replace("+", r"\+")):
        params.from_dict(_mutate(good, path, value), "p.json")


@pytest.mark.parametrize("text,message", [("{", "not valid JSON"), ('{"format": NaN}', "non-finite number NaN"), ("[]", "JSON object")])
def test_malformed_json(tmp_path, text, message):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(ParamsError, match=message) as err:
        params.load(path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ParamsError, match="nope.json: cannot read"):
        params.load(tmp_path / "nope.json")


def test_save_refuses_invalid_and_keeps_the_old_file(tmp_path):
    path = tmp_path / "p.json"
    params.save(gaits.hexapod_gait("forward"), path)
    before = path.read_text()
    bad = gaits.hexapod_gait("forward").replace(params=gaits.hexapod_params("forward")._replace(R=np.array([np.nan, 0, 0])))
    with pytest.raises(ParamsError, match="field 'R' has a non-finite value"):
        params.save(bad, path)
    assert path.read_text() == before
