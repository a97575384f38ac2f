"""Fingertip pad poses in the hand frame from the hand joints (pinocchio, no MuJoCo).

The grasp-link estimator maps each pad's quadrant reading to hand axes with
`hand_M_pad` (GraspLinkEstimator's `pad_frames(hand_joints)` callable). In-process the
lockstep loop reads the emulator's site poses; a ROS node only has `hand/joint_states`,
so this computes the same poses from the robot's kinematic model file (the `<finger>_pad`
sites of models/panda_barrett.xml, which pinocchio loads as frames).

Joint names are those of `hand/joint_states` (docs/conventions.md): `spread` drives both
spread joints of the model (f1 by +s, f2 by -s, the model's f2 axis is mirrored).
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping

import pinocchio as pin

from physint_ros.core.kinematics import MODEL_FILE

FINGERS = ('f1', 'f2', 'f3')
_MODEL_JOINTS = {'spread': ('f1_spread', 'f2_spread'), 'f1_prox': ('f1_prox',),
                 'f1_dist': ('f1_dist',), 'f2_prox': ('f2_prox',), 'f2_dist': ('f2_dist',),
                 'f3_prox': ('f3_prox',), 'f3_dist': ('f3_dist',)}


class PadFrames:
    """`pad_frames(hand_joints) -> {finger: hand_M_pad}` for a hand frame `ee_M_hand`.

    hand_joints: joint name -> rad (missing joints keep their last value, 0 at first).
    The arm joints do not matter (the poses are relative to the flange).
    """

    def __init__(self, ee_M_hand: pin.SE3, model_path: str | Path | None = None):
        path = Path(model_path) if model_path is not None else MODEL_FILE
        self.model = pin.buildModelFromMJCF(str(path))
        self.data = self.model.createData()
        missing = [f'{f}_pad' for f in FINGERS if not self.model.existFrame(f'{f}_pad')]
        if missing or not self.model.existFrame('ee'):
            raise ValueError(f'PadFrames: {path.name} lacks frames {missing or ["ee"]}')
        self._ee = self.model.getFrameId('ee')
        self._pads = {f: self.model.getFrameId(f'{f}_pad') for f in FINGERS}
        self._q = pin.neutral(self.model)
        self._index = {}
        for name, model_joints in _MODEL_JOINTS.items():
            self._index[name] = [self.model.joints[self.model.getJointId(j)].idx_q
                                 for j in model_joints]
        self.ee_M_hand = pin.SE3(ee_M_hand)

    def __call__(self, hand_joints: Mapping[str, float] | None) -> dict[str, pin.SE3]:
        for name, value in (hand_joints or {}).items():
            for idx in self._index.get(name, ()):
                self._q[idx] = float(value)
        pin.framesForwardKinematics(self.model, self.data, self._q)
        world_M_hand = self.data.oMf[self._ee] * self.ee_M_hand
        return {f: world_M_hand.actInv(self.data.oMf[fid]) for f, fid in self._pads.items()}


__all__ = ['PadFrames', 'FINGERS']
