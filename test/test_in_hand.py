"""In-hand pose from the fingertip pads (core.control.in_hand): the pair / lone finger
roles, the face's turn from a pad's plane fit, and the part's offset along the spread
axis, each against synthetic pressure images whose answer is built in."""
import math

import numpy as np
import pinocchio as pin
import pytest

from physint_ros.core.control.in_hand import finger_roles, pad_turn, pair_offset
from physint_ros.core.estimation.grasp_link import taxel_xy
from physint_ros.core.pad_frames import PadFrames

PITCH = 0.0045
K_PAD = 68.0            # kPa per mm
THRESHOLD = 5.0         # kPa
STRAIGHT = {'spread': 0.0, 'f1_prox': 0.0, 'f1_dist': 0.0, 'f2_prox': 0.0, 'f2_dist': 0.0,
            'f3_prox': 0.0, 'f3_dist': 0.0}
SPREAD_H = np.array([0.0, 1.0, 0.0])
# pad Z along hand +x, pad X along hand z (the approach axis), pad Y = Z x X = hand -y
R_PAD = np.column_stack([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])


@pytest.fixture(scope='module')
def straight():
    return PadFrames(pin.SE3.Identity())(STRAIGHT)


def rot_z(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def taxels_h(frame):
    """(8, 5, 3) taxel positions in the hand frame."""
    x, y = taxel_xy(PITCH)
    local = np.stack([x, y, np.zeros_like(x)], axis=-1)
    return local @ frame.rotation.T + frame.translation


def turned_pad(theta_deg, d0_mm):
    """A flat face pressed d0 into the pad and turned theta about the pad's X: deeper
    toward -y (the docstring: deeper toward +y = turned by -atan(slope))."""
    _, y = taxel_xy(PITCH)
    depth_mm = d0_mm + y * 1e3 * math.tan(math.radians(-theta_deg))
    return K_PAD * np.clip(depth_mm, 0.0, None)


def test_finger_roles_enclosing_pinch_and_two_fingers(straight):
    """Straight preshape: f1, f2 pair and f3 lone; tip pinch and a two-finger hand: None."""
    roles = finger_roles(straight)
    assert roles is not None
    assert set(roles.pair) == {'f1', 'f2'} and roles.lone == 'f3'
    pinch = PadFrames(pin.SE3.Identity())(dict(STRAIGHT, spread=1.5708))
    assert finger_roles(pinch) is None
    assert finger_roles({f: straight[f] for f in ('f1', 'f2')}) is None


@pytest.mark.parametrize('theta_deg', [5.0, -8.0])
def test_pad_turn_recovers_built_turn(theta_deg):
    """A face turned theta about the hand's approach axis (pad X) reads theta (0.2 deg),
    also when the shallow side of the pad falls under the threshold."""
    frame = pin.SE3(R_PAD, np.array([-0.02, 0.0, 0.2]))
    for d0_mm in (1.5, 0.5):
        p = turned_pad(theta_deg, d0_mm)
        if d0_mm == 0.5:
            assert (p <= THRESHOLD).any()          # a partial touch
        turn = pad_turn(p, frame, np.array([0.0, 0.0, 1.0]), THRESHOLD, PITCH, K_PAD)
        assert turn is not None
        assert math.degrees(turn) == pytest.approx(theta_deg, abs=0.2)
        # about the hand's y (the pad's -Y) there is no turn
        assert pad_turn(p, frame, np.array([0.0, 1.0, 0.0]), THRESHOLD, PITCH,
                        K_PAD) == pytest.approx(0.0, abs=1e-9)


def test_pad_turn_one_column_none_and_bad_shape_raises():
    """One touched column gives no slope (None); a wrong-shape image raises ValueError."""
    frame = pin.SE3(R_PAD, np.zeros(3))
    p = np.zeros((8, 5))
    p[:, 2] = 40.0
    assert pad_turn(p, frame, np.array([0.0, 0.0, 1.0]), THRESHOLD, PITCH, K_PAD) is None
    with pytest.raises(ValueError):
        pad_turn(np.full((5, 8), 40.0), frame, np.array([0.0, 0.0, 1.0]), THRESHOLD,
                 PITCH, K_PAD)


def test_pad_turn_on_model_f3_pad(straight):
    """f3's model pad against a face turned +6 deg about hand Z, depth from the geometry
    of the taxels in the hand frame: reads +6 deg (0.5 deg)."""
    frame = straight['f3']
    normal = rot_z(6.0) @ frame.rotation[:, 2]
    pen = (taxels_h(frame) - frame.translation) @ normal      # m, into the part
    p = K_PAD * np.clip(pen + 0.0003, 0.0, None) * 1e3
    turn = pad_turn(p, frame, np.array([0.0, 0.0, 1.0]), THRESHOLD, PITCH, K_PAD)
    assert turn is not None
    assert math.degrees(turn) == pytest.approx(6.0, abs=0.5)


def part_touch(frame, c, extent=0.06, kpa=20.0):
    """20 kPa on the taxels whose hand y lies on a part of `extent` centred at y = c
    (1e-9 inclusive: an end on a taxel centre touches it)."""
    s = taxels_h(frame) @ SPREAD_H
    return np.where(np.abs(s - c) <= 0.5 * extent + 1e-9, kpa, 0.0)


@pytest.mark.parametrize('c', [-0.012, 0.0105, 0.014])
def test_pair_offset_from_one_sided_touch(straight, c):
    """A 0.06 m part centred at hand y = c, its end across one pad of the pair: the centre
    is read within half a pitch of c."""
    roles = finger_roles(straight)
    touches = {f: (part_touch(straight[f], c), straight[f]) for f in roles.pair}
    one_sided = [f for f, (p, _) in touches.items() if 0 < (p > THRESHOLD).sum() < 40]
    assert len(one_sided) == 1                 # the other pad is touched across its width
    centre = pair_offset(touches, None, straight, roles, 0.06, SPREAD_H, THRESHOLD, PITCH)
    assert centre is not None
    assert abs(centre - c) <= 0.5 * PITCH + 1e-9


def test_pair_offset_closed_on_air(straight):
    """f1 closed on air: the centre lies beyond f1's inner pad edge less half the extent
    (negative, within 6 mm of -0.0185)."""
    roles = finger_roles(straight)
    touches = {'f2': (np.full((8, 5), 20.0), straight['f2'])}
    centre = pair_offset(touches, 'f1', straight, roles, 0.06, SPREAD_H, THRESHOLD, PITCH)
    inner_edge = float((taxels_h(straight['f1']) @ SPREAD_H).min()) - 0.5 * PITCH
    assert centre < inner_edge - 0.03 < 0.0
    assert centre == pytest.approx(-0.0185, abs=0.006)


def test_pair_offset_rejects_end_off_the_lone_pad(straight):
    """f1 touched only on its outer column would put the part's centre ~62 mm out, off
    what the full-width lone f3 touch holds: None with the lone pad, that end without."""
    roles = finger_roles(straight)
    s1 = taxels_h(straight['f1']) @ SPREAD_H
    p1 = np.where(np.isclose(s1, s1.max()), 20.0, 0.0)
    touches = {'f1': (p1, straight['f1']), 'f2': (np.full((8, 5), 20.0), straight['f2'])}
    args = (touches, None, straight, roles, 0.06, SPREAD_H, THRESHOLD, PITCH)
    assert pair_offset(*args) == pytest.approx(s1.max() - 0.5 * PITCH + 0.03, abs=1e-9)
    lone = (np.full((8, 5), 20.0), straight['f3'])
    assert pair_offset(*args, lone=lone) is None
