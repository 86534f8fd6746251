"""Bad values are rejected with the package's error type, naming the field; good ones run."""

import math
from dataclasses import fields, replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import quadbench as qb
from quadbench.control.bsc import BSCGains

_PARAM_FIELDS = [f.name for f in fields(qb.QuadParams)]
_values = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 5),
                    st.sampled_from(["1.0", None, True]))


@settings(max_examples=300, deadline=None)
@given(field=st.sampled_from(_PARAM_FIELDS), value=_values)
def test_quadparams_accepts_or_names_the_field(field, value):
    try:
        p = replace(qb.QuadParams.paper(), **{field: value})
    except qb.QuadbenchError as exc:
        assert f"QuadParams.{field}" in str(exc)
    else:
        assert all(math.isfinite(getattr(p, f)) for f in _PARAM_FIELDS)
        assert p.m > 0 and p.omega_max > p.omega_min


@settings(max_examples=200, deadline=None)
@given(field=st.sampled_from([f.name for f in fields(BSCGains)]), value=_values)
def test_gains_accept_or_name_the_field(field, value):
    try:
        g = BSCGains().with_values(**{field: value})
    except qb.QuadbenchError as exc:
        assert f"BSCGains.{field}" in str(exc)
    else:
        assert getattr(g, field) > 0


@settings(max_examples=40, deadline=None)
@given(dt=st.one_of(st.floats(-1, 0.01), st.just(math.nan)),
       duration=st.one_of(st.floats(-1, 0.5), st.just(math.inf)))
def test_simulate_rejects_bad_time_grid_or_runs(dt, duration):
    try:
        res = qb.simulate("bsc", "hover", dt=dt, duration=duration, log_every=0)
    except qb.QuadbenchError as exc:
        assert "dt" in str(exc) or "duration" in str(exc)
    else:
        assert dt > 0 and duration > 0
        # the run reached its end, or stopped at the time it reports
        end = res.collapse_time if res.status.failed else res.config["duration"]
        assert res.metrics["t_end"] == pytest.approx(end, rel=1e-12)


def test_unknown_option_is_named():
    with pytest.raises(qb.InvalidParameterError, match="unknown option 'dtt'"):
        qb.simulate("bsc", "hover", dtt=1e-3)
