"""The shared validators (neuro.checks): exact messages, the error class chosen, did-you-mean."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from neuro.checks import CheckError, Checks, did_you_mean
from neuro.neat import NeatConfigError, NeatParams
from neuro.topology import Topology, TopologyError
from swarm2d import checks as swarm2d_checks
from swarm2d.errors import ConfigError

check = Checks()


def message(fn, *args, **kw) -> str:
    with pytest.raises(CheckError) as err:
        fn(*args, **kw)
    return str(err.value)


def test_did_you_mean_suggests_the_closest_else_lists_the_options():
    assert did_you_mean("widht", ["width", "height"]) == " (did you mean 'width'?)"
    assert did_you_mean("zzz", ["width", "height"]) == " (expected one of: height, width)"
    assert did_you_mean("zzz", ["width", "height"], fallback=False) == ""
    assert did_you_mean("x", []) == ""
    assert did_you_mean(12, [120, "a"]) == " (did you mean '120'?)"  # compared as text


def test_check_error_has_path_and_message():
    e = CheckError("topology.dt", "expected a number > 0.0, got 0")
    assert (e.path, e.message, str(e)) == ("topology.dt", "expected a number > 0.0, got 0",
                                           "topology.dt: expected a number > 0.0, got 0")
    e = CheckError("NeatSpec.bounds: duplicate kinds")  # the one-string form
    assert (e.path, e.message, str(e)) == ("NeatSpec.bounds", "duplicate kinds",
                                           "NeatSpec.bounds: duplicate kinds")
    assert (CheckError("no path here").path, str(CheckError("no path here"))) == ("", "no path here")


@pytest.mark.parametrize("call, text", [
    (lambda: check.num("x", "a.b"), "a.b: expected a number, got 'x'"),
    (lambda: check.num(True, "a.b"), "a.b: expected a number, got True"),
    (lambda: check.num(None, "a.b"), "a.b: expected a number, got None"),
    (lambda: check.num(math.inf, "a.b"), "a.b: expected a finite number, got inf"),
    (lambda: check.num(math.nan, "a.b", integer=True), "a.b: expected an integer, got nan"),
    (lambda: check.num("3", "a.b", integer=True), "a.b: expected an integer, got '3'"),
    (lambda: check.num(2.5, "a.b", integer=True), "a.b: expected an integer, got 2.5"),
    (lambda: check.num(-1, "a.b", lo=0.0), "a.b: expected a number >= 0.0, got -1"),
    (lambda: check.num(0, "a.b", lo=0.0, lo_open=True), "a.b: expected a number > 0.0, got 0"),
    (lambda: check.num(0, "a.b", lo=1, integer=True), "a.b: expected an integer >= 1, got 0"),
    (lambda: check.num(1.5, "a.b", hi=1.0), "a.b: expected a number <= 1.0, got 1.5"),
    (lambda: check.boolean(1, "a.b"), "a.b: expected true or false, got 1"),
    (lambda: check.string("", "a.b"), "a.b: expected a non-empty string, got ''"),
    (lambda: check.string(3, "a.b", nonempty=False), "a.b: expected a string, got 3"),
    (lambda: check.string(None, "a.b", what="a colour name"), "a.b: expected a colour name, got None"),
    (lambda: check.choice("tanhh", "a.b", ("sigmoid", "tanh")),
     "a.b: expected one of ['sigmoid', 'tanh'], got 'tanhh' (did you mean 'tanh'?)"),
    (lambda: check.choice("relu", "a.b", ("sigmoid", "tanh")),
     "a.b: expected one of ['sigmoid', 'tanh'], got 'relu'"),
    (lambda: check.obj([1], "a.b"), "a.b: expected an object, got list [1]"),
    (lambda: check.keys({"widht": 1}, "w", ("width", "height")),
     "w.widht: unknown key (did you mean 'width'?)"),
    (lambda: check.keys({"zz": 1}, "w", ("width", "height")),
     "w.zz: unknown key (expected one of: height, width)"),
    (lambda: check.keys({"zz": 1}, "", ("width",)), "zz: unknown key (expected one of: width)"),
    (lambda: check.keys({}, "w", ("a", "b"), ("b", "a")), "w.b: missing required key"),
    (lambda: check.keys({}, "w", ("a", "b"), {"b", "a"}), "w.a: missing required key"),  # a set: sorted
    (lambda: check.keys("x", "w", ("a",)), "w: expected an object, got str 'x'"),
])
def test_messages(call, text):
    with pytest.raises(CheckError) as err:
        call()
    assert str(err.value) == text and err.value.path == text.split(": ", 1)[0]


def test_values_are_returned_converted():
    assert check.num(3, "p") == 3.0 and isinstance(check.num(3, "p"), float)
    assert check.num(2.0, "p", integer=True) == 2 and isinstance(check.num(2.0, "p", integer=True), int)
    assert check.num(np.int64(4), "p", integer=True) == 4 and check.num(np.float32(0.5), "p") == 0.5
    assert check.num(1.0, "p", lo=0.0, hi=1.0) == 1.0 and check.num(0.0, "p", lo=0.0) == 0.0
    d = {"a": 1}
    assert check.keys(d, "p", ("a",), ("a",)) is d and check.obj(d, "p") is d
    assert check.choice("tanh", "p", ("sigmoid", "tanh")) == "tanh" and check.boolean(False, "p") is False
    assert check.string("", "p", nonempty=False) == ""


@given(st.floats(allow_nan=True, allow_infinity=True), st.floats(-1e6, 1e6), st.booleans())
def test_num_accepts_exactly_the_finite_values_above_the_bound(x, lo, lo_open):
    ok = math.isfinite(x) and (x > lo if lo_open else x >= lo)
    try:
        got = check.num(x, "p", lo=lo, lo_open=lo_open)
    except CheckError:
        assert not ok
    else:
        assert ok and got == x


def test_each_caller_gets_its_own_error_class():
    with pytest.raises(TopologyError) as err:
        Topology.from_config({"stimuli": {}, "ensembles": {}, "outputs": {}, "synapses": {}, "dt": "x"})
    assert str(err.value) == "topology.dt: expected a number, got 'x'"
    with pytest.raises(NeatConfigError) as err:
        NeatParams.from_config({"c3": "x"}, path="p.params")
    assert str(err.value) == "p.params.c3: expected a number, got 'x'"
    with pytest.raises(ConfigError) as err:
        swarm2d_checks.num("x", "world.width")
    assert str(err.value) == "world.width: expected a number, got 'x'" and err.value.source is None
    assert issubclass(TopologyError, CheckError) and issubclass(NeatConfigError, CheckError)
    assert issubclass(ConfigError, CheckError)


def test_the_same_mistake_reads_the_same_in_every_section():
    """An unknown key, a bad count and a bad choice in topology, NEAT params and world give one wording."""
    unknown = [message(Topology.from_config, {"stimuli": {}, "ensembles": {}, "outputs": {}, "synapses": {},
                                               "dtt": 0.1}),
               message(NeatParams.from_config, {"c33": 1.0}, path="topology"),
               message(swarm2d_checks.keys, {"c33": 1}, "topology", ("dt", "c3"))]
    assert [u.split(": ", 1)[1] for u in unknown] == ["unknown key (did you mean 'dt'?)",
                                                      "unknown key (did you mean 'c3'?)",
                                                      "unknown key (did you mean 'c3'?)"]
    assert (message(NeatParams.from_config, {"tournament_size": 2.5}, path="x")
            == message(swarm2d_checks.num, 2.5, "x.tournament_size", lo=1, integer=True)
            == "x.tournament_size: expected an integer, got 2.5")
