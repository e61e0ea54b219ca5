"""The master's divergence detector per axis, at its documented limits (docs/faults.md#divergence: a run ends as
diverged with |roll| or |pitch| above 1.2 rad, or a position error above 50 m). Yaw is a
controlled coordinate that may take any value: no yaw makes the aircraft lost.

Each limit is probed 1e-6 beyond and 1e-6 within: far above round-off of the values
(1e-16 rad, 1e-14 m), far below any meaningful attitude or distance."""
import pytest

from cosim.loop.master import Diverged, _check

MAX_TILT, MAX_POSITION_ERROR = 1.2, 50.0
REF = [0.5, 2.7, 1.0]                      # a position reference off the origin: errors, not positions
EPS = 1e-6


def state(phi=0.0, theta=0.0, psi=0.0, position=REF):
    return [phi, theta, psi, *position]


def displaced(axis, by):
    position = list(REF)
    position[axis] += by
    return position


@pytest.mark.parametrize("sign", [1, -1])
@pytest.mark.parametrize("angle", ["phi", "theta"])
def test_roll_or_pitch_alone_beyond_the_limit_diverges(angle, sign):
    with pytest.raises(Diverged, match=r"t = 3\.250 s: \|roll\| or \|pitch\|"):
        _check(state(**{angle: sign * (MAX_TILT + EPS)}), REF, 3.25)


@pytest.mark.parametrize("sign", [1, -1])
@pytest.mark.parametrize("angle", ["phi", "theta"])
def test_roll_or_pitch_just_within_the_limit_does_not(angle, sign):
    _check(state(**{angle: sign * (MAX_TILT - EPS)}), REF, 3.25)


@pytest.mark.parametrize("psi", [MAX_TILT + EPS, -(MAX_TILT + EPS), 3.1, -3.1])
def test_yaw_beyond_the_tilt_limit_does_not_diverge(psi):
    _check(state(psi=psi), REF, 3.25)


def test_yaw_beyond_the_limit_with_roll_and_pitch_within_does_not_diverge():
    _check(state(phi=MAX_TILT - EPS, theta=-(MAX_TILT - EPS), psi=3.0), REF, 3.25)


@pytest.mark.parametrize("sign", [1, -1])
@pytest.mark.parametrize("axis", [0, 1, 2])
def test_each_position_axis_beyond_the_error_limit_diverges(axis, sign):
    with pytest.raises(Diverged, match=r"t = 3\.250 s: position error 50\.0 m exceeds"):
        _check(state(position=displaced(axis, sign * (MAX_POSITION_ERROR + EPS))), REF, 3.25)


@pytest.mark.parametrize("sign", [1, -1])
@pytest.mark.parametrize("axis", [0, 1, 2])
def test_each_position_axis_just_within_the_error_limit_does_not(axis, sign):
    _check(state(position=displaced(axis, sign * (MAX_POSITION_ERROR - EPS))), REF, 3.25)


def test_a_position_far_from_the_origin_but_on_its_reference_does_not_diverge():
    far = [120.0, -80.0, 60.0]
    _check(state(position=far), far, 3.25)
