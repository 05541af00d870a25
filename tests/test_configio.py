"""Typed configs refuse unknown keys, wrong types and out-of-range values, naming the field."""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from robodraw_core.configio import from_dict, load_config
from robodraw_core.errors import ConfigError


@dataclass(frozen=True)
class Inner:
    k: int = 1


@dataclass(frozen=True)
class Cfg:
    threshold: float = field(default=0.3, metadata={"range": (0.0, 10.0)})
    name: str = "x"
    sizes: tuple[int, ...] = (1, 2)
    inner: Inner = Inner()


def test_defaults_and_coercion():
    c = from_dict(Cfg, {"threshold": 1, "sizes": [3, 4], "inner": {"k": 5}})
    assert c.threshold == 1.0 and isinstance(c.threshold, float)
    assert c.sizes == (3, 4) and c.inner.k == 5


@pytest.mark.parametrize("data, msg", [
    ({"treshold": 1.0}, "unknown key"),
    ({"threshold": "high"}, "threshold: expected a number"),
    ({"threshold": 11.0}, r"threshold: expected a value in \[0.0, 10.0\], got 11.0"),
    ({"inner": {"k": "a"}}, "inner.k: expected an integer"),
])
def test_bad_values_are_named(data, msg):
    with pytest.raises(ConfigError, match=msg):
        from_dict(Cfg, data)


def test_yaml_errors_name_the_file(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("threshold: [1, 2\n")
    with pytest.raises(ConfigError, match="c.yaml: malformed YAML"):
        load_config(Cfg, p)
    p.write_text("threshold: -1\n")
    with pytest.raises(ConfigError, match="c.yaml: threshold"):
        load_config(Cfg, p)
