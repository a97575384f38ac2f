"""MuJoCo scene builder (DESIGN.md, Emulator): robot + hand + pads + F/T + objects + floor.

The robot comes from the shared model file `physint_ros/models/panda_barrett.xml` (the one
pinocchio also loads); this module adds, with `mujoco.MjSpec`, what only the physics needs:

* the robot base pose `world_M_base` (default a 0.5 m pedestal, docs/conventions.md),
* the floor and the pedestal,
* one 8 x 5 tactile pad per fingertip: a builtin `plate` mesh (non-colliding) on the inner
  face of the distal link and MuJoCo's `tactile` sensor over it (the colliding distal box
  triggers it); the compiler moves the plate one mesh-scale along its normal, so the geom is
  placed one scale out and the taxels land on the pad surface (checked in test_scene.py),
* every object of the scene from its box-tree model (config/objects/*.yaml): one body per
  part named `<object>/<part>`, its box geom, its joint (hinge / slide with axis, origin and
  range of the YAML), the `dynamics` block (damping, Coulomb friction loss, spring stiffness
  and rest position, mass, stop stiffness) and a hard stop at the ends of the range.

The result is an immutable `Scene`: the compiled `MjModel` plus the indices the emulator needs.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math
from pathlib import Path
from typing import Mapping, Sequence

import mujoco
import numpy as np
import pinocchio as pin
import yaml

from physint_ros.core.hands import PadSpec
from physint_ros.core.kinematics import ARM_JOINTS, MODEL_FILE, PANDA_READY
from physint_ros.core.object_model import load_object_model, ObjectModel
from physint_ros.core.se3 import quat_xyzw, se3_from_xyz_rpy
from physint_ros.resources import resolve_named

HAND_JOINTS = ('spread', 'f1_prox', 'f1_dist', 'f2_prox', 'f2_dist', 'f3_prox', 'f3_dist')
FINGERS = ('f1', 'f2', 'f3')
# `spread` drives both spread joints of the model (f1 by +s, f2 by -s about the palm normal).
_HAND_MODEL_JOINTS = {'spread': ('f1_spread', 'f2_spread'), 'f1_prox': ('f1_prox',),
                      'f1_dist': ('f1_dist',), 'f2_prox': ('f2_prox',), 'f2_dist': ('f2_dist',),
                      'f3_prox': ('f3_prox',), 'f3_dist': ('f3_dist',)}
DEFAULT_BASE = se3_from_xyz_rpy([0.0, 0.0, 0.5], [0.0, 0.0, 0.0])
DEFAULT_DENSITY = 250.0        # kg/m^3 of a part without a mass (hollow furniture panels)
OBJECT_FRICTION = (0.8, 0.02, 0.001)
# Contact softness shared by the robot (model file) and the scene: time constant 5 ms
# (>= 2 physics steps at 1 ms), critically damped, impedance 0.95-0.99 over 1 mm.
CONTACT_SOLREF = (0.005, 1.0)
CONTACT_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
STOP_SOLIMP = (0.95, 0.95, 0.001, 0.5, 2.0)
PAD_MESH_SCALE_Z = 0.001       # plate thickness scale (m); the compiler offsets it by this
SCENE_CONTYPE, SCENE_CONAFFINITY = 1, 3     # robot geoms: contype 2, conaffinity 1


class SceneError(ValueError):
    """A scene that cannot be built (bad object, bad pose, bad hand configuration)."""


# --- hand configuration (config/hands/<hand>.yaml) ---------------------------------------
@dataclass(frozen=True)
class HandConfig:
    """What the emulator reads from the hand file: mass and centre of mass beyond the F/T
    sensor (kg, m in the ft_sensor frame), the sensor pose in `ee`, the pads and the postures
    (joint targets by hand joint name, closing targets, hand frame EMH)."""

    name: str
    mass: float
    center_of_mass: np.ndarray
    ee_M_ft: pin.SE3
    pad: PadSpec
    postures: Mapping[str, Mapping]
    source: str = ''

    def posture_targets(self, posture: str, which: str = 'joints') -> dict[str, float]:
        """Finger targets (rad) of a posture: `which` = 'joints' (preshape) or 'close'
        (the closing targets merged over the preshape)."""
        if posture not in self.postures:
            raise SceneError(f'{self.source}: no posture {posture!r} '
                             f'(postures: {", ".join(self.postures)})')
        if which not in ('joints', 'close'):
            raise ValueError(f"posture_targets: which must be 'joints' or 'close', got {which!r}")
        entry = self.postures[posture]
        targets = {k: float(v) for k, v in (entry.get('joints') or {}).items()}
        if which == 'close':
            targets.update({k: float(v) for k, v in (entry.get('close') or {}).items()})
        return targets

    def ee_M_hand(self, posture: str) -> pin.SE3:
        frame = self.postures[posture].get('hand_frame', {})
        return se3_from_xyz_rpy(frame.get('xyz', [0, 0, 0]), frame.get('rpy', [0, 0, 0]))


def load_hand_config(name_or_path: str | Path = 'barrett') -> HandConfig:
    path = resolve_named('hands', name_or_path)
    data = yaml.safe_load(path.read_text())
    try:
        pad = data['geometry']['pad']
        ft = data.get('ft_sensor', {})
        cfg = HandConfig(
            name=str(data['name']), mass=float(data['mass']),
            center_of_mass=np.asarray(data['center_of_mass'], dtype=float),
            ee_M_ft=se3_from_xyz_rpy(ft.get('xyz', [0, 0, 0]), ft.get('rpy', [0, 0, 0])),
            pad=PadSpec(int(pad['rows']), int(pad['cols']), float(pad['pitch']),
                        float(pad['stiffness_kpa_per_mm'])),
            postures=dict(data.get('postures') or {}), source=str(path))
    except (KeyError, TypeError, ValueError) as err:
        raise SceneError(f'{path}: hand configuration: missing or bad field ({err})') from None
    for posture, entry in cfg.postures.items():
        for key in ('joints', 'close'):
            bad = sorted(set((entry or {}).get(key) or {}) - set(HAND_JOINTS))
            if bad:
                raise SceneError(f'{path}: postures.{posture}.{key}: unknown joints {bad} '
                                 f'(known: {", ".join(HAND_JOINTS)})')
    return cfg


# --- the built scene --------------------------------------------------------------------
@dataclass(frozen=True)
class PadLayout:
    """Where one fingertip's taxels are: `index[row, col]` is the taxel's vertex number in
    the sensor output (row 0 at the tip end, column 0 at +Y, docs/conventions.md)."""

    finger: str
    sensor_adr: int         # first depth value in sensordata
    nvert: int
    index: np.ndarray       # (rows, cols) int
    site_id: int            # the `<finger>_pad` site (pad frame)
    geom_id: int            # the plate geom
    taxel_xy: np.ndarray    # (rows, cols, 2) taxel position in the pad frame (m)


@dataclass(frozen=True)
class ObjectJoint:
    name: str               # `<object>/<part>`
    kind: str               # 'revolute' | 'prismatic'
    joint_id: int
    qpos_adr: int
    dof_adr: int


@dataclass
class Scene:
    """A compiled scene. `model` is not to be modified; make one MjData with new_data()."""

    model: mujoco.MjModel
    objects: list[ObjectModel]
    world_M_base: pin.SE3
    q_arm0: np.ndarray
    hand0: dict[str, float]
    hand: HandConfig
    arm_qpos: np.ndarray
    arm_dof: np.ndarray
    arm_pos_act: np.ndarray
    arm_vel_act: np.ndarray
    hand_qpos: dict[str, int]
    hand_dof: dict[str, int]
    hand_act: dict[str, tuple[int, ...]]
    ft_force_adr: int
    ft_torque_adr: int
    ee_site: int
    ft_site: int
    pads: dict[str, PadLayout]
    object_joints: list[ObjectJoint]
    free_bodies: dict[str, int] = field(default_factory=dict)   # `<object>/<part>` -> body
    excluded_pairs: list[tuple[str, str]] = field(default_factory=list)

    def new_data(self) -> mujoco.MjData:
        """An MjData at the initial configuration (arm q_arm0, hand hand0, servos on it)."""
        data = mujoco.MjData(self.model)
        data.qpos[self.arm_qpos] = self.q_arm0
        data.ctrl[self.arm_pos_act] = self.q_arm0
        data.ctrl[self.arm_vel_act] = 0.0
        for name, value in self.hand0.items():
            for adr in _hand_adrs(self, name):
                data.qpos[adr] = value
            for act in self.hand_act[name]:
                data.ctrl[act] = value
        mujoco.mj_forward(self.model, data)
        return data

    @property
    def timestep(self) -> float:
        return float(self.model.opt.timestep)

    def body_id(self, name: str) -> int:
        bid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
        if bid < 0:
            raise SceneError(f'scene has no body {name!r}')
        return bid


def _hand_adrs(scene: Scene, name: str) -> list[int]:
    if name == 'spread':
        return [scene.hand_qpos['spread'], scene.hand_qpos['f2_spread']]
    return [scene.hand_qpos[name]]


# --- objects ------------------------------------------------------------------------------
def resolve_objects(objects: Sequence[str | Path | ObjectModel],
                    base: Path | None = None) -> list[ObjectModel]:
    """Object models from names in config/objects/, paths (relative to `base`) or models."""
    out = []
    for ref in objects:
        if isinstance(ref, ObjectModel):
            out.append(ref)
        else:
            out.append(load_object_model(resolve_named('objects', ref, base)))
    names = [m.name for m in out]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise SceneError(f'objects {dupes} appear more than once in the scene')
    return out


def _topological(model: ObjectModel) -> list:
    order, placed = [], set()
    pending = list(model)
    while pending:
        progressed = False
        for part in list(pending):
            if part.parent is None or part.parent in placed:
                order.append(part)
                placed.add(part.name)
                pending.remove(part)
                progressed = True
        if not progressed:   # cannot happen for a validated model
            raise SceneError(f'{model.source}: parts {[p.name for p in pending]} unreachable')
    return order


def _is_free(model: ObjectModel, part, liftable_max: float) -> bool:
    """A root without a joint is a free (liftable) body when declared liftable or, with no
    class, when its longest extent is at most `liftable_max` (DESIGN.md, size classes)."""
    if part.parent is not None or part.joint is not None:
        return False
    if part.declared_class is not None:
        return part.declared_class == 'liftable'
    return float(np.max(part.size)) <= liftable_max


def _box_inertia(mass: float, size: np.ndarray) -> list[float]:
    sx, sy, sz = (float(v) for v in size)
    return [mass / 12 * (sy ** 2 + sz ** 2), mass / 12 * (sx ** 2 + sz ** 2),
            mass / 12 * (sx ** 2 + sy ** 2)]


def _set_pose(element, M: pin.SE3) -> None:
    element.pos = [float(v) for v in M.translation]
    x, y, z, w = quat_xyzw(M.rotation)
    element.quat = [float(w), float(x), float(y), float(z)]


def _add_object(spec: mujoco.MjSpec, model: ObjectModel, liftable_max: float,
                rgba_index: int) -> list[tuple[str, str]]:
    """Add the bodies of one object; returns [(joint name, kind)] of its moving joints."""
    palette = [(0.75, 0.6, 0.42, 1), (0.55, 0.65, 0.75, 1), (0.6, 0.72, 0.55, 1),
               (0.78, 0.55, 0.55, 1), (0.7, 0.7, 0.6, 1)]
    bodies = {}
    moving = []
    for part in _topological(model):
        name = f'{model.name}/{part.name}'
        if part.parent is None:
            parent = spec.worldbody
            M = model.world_M_base * part.parent_M_part
        else:
            parent = bodies[part.parent]
            M = part.parent_M_part
        body = parent.add_body(name=name)
        _set_pose(body, M)
        dyn = part.dynamics
        mass = dyn.mass if dyn.mass is not None else DEFAULT_DENSITY * float(np.prod(part.size))
        body.explicitinertial = True
        body.mass = float(mass)
        body.ipos = [0.0, 0.0, 0.0]
        body.inertia = _box_inertia(mass, part.size)
        color = palette[(rgba_index + len(bodies)) % len(palette)]
        body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=[float(v) for v in part.half], rgba=color,
                      contype=SCENE_CONTYPE, conaffinity=SCENE_CONAFFINITY, condim=3,
                      friction=list(OBJECT_FRICTION), solref=list(CONTACT_SOLREF),
                      solimp=list(CONTACT_SOLIMP))
        bodies[part.name] = body
        joint = part.joint
        if joint is not None and joint.moves:
            kind = mujoco.mjtJoint.mjJNT_HINGE if joint.type == 'revolute' \
                else mujoco.mjtJoint.mjJNT_SLIDE
            j = body.add_joint(name=name, type=kind, axis=[float(v) for v in joint.axis],
                               pos=[float(v) for v in joint.origin])
            j.damping = [float(dyn.damping), 0.0, 0.0]
            j.frictionloss = float(dyn.friction)
            j.stiffness = [float(dyn.spring), 0.0, 0.0]
            j.springref = float(dyn.rest)
            j.armature = 1e-4 if joint.type == 'revolute' else 1e-3
            if joint.range is not None:
                j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
                j.range = [float(joint.range[0]), float(joint.range[1])]
                j.solimp_limit = list(STOP_SOLIMP)
            moving.append((name, joint.type))
        elif _is_free(model, part, liftable_max):
            body.add_freejoint(name=name)
    return moving


def _stop_solref(spec: mujoco.MjSpec, model: mujoco.MjModel, objects: list[ObjectModel],
                 timestep: float) -> None:
    """Joint-range stops: a hard stop by default (time constant 2 physics steps); with
    dynamics.stop_stiffness k (N m/rad or N/m) MuJoCo's direct format with the joint's own
    inertia I, so that the stop pushes back like k: stiffness = k (1 - d) / I."""
    d = STOP_SOLIMP[0]
    for obj in objects:
        for part in obj:
            if part.joint is None or not part.joint.moves or part.joint.range is None:
                continue
            name = f'{obj.name}/{part.name}'
            j = spec.joint(name)
            k_stop = part.dynamics.stop_stiffness
            if k_stop is None:
                j.solref_limit = [2.0 * timestep, 1.0]
                continue
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            inv_inertia = float(model.dof_invweight0[model.jnt_dofadr[jid]])
            k_acc = k_stop * (1.0 - d) * inv_inertia
            k_acc = min(k_acc, 0.25 / timestep ** 2)   # keep the stop integrable
            j.solref_limit = [-k_acc, -2.0 * math.sqrt(k_acc)]


# --- pads -----------------------------------------------------------------------------------
def _add_pads(spec: mujoco.MjSpec, pad: PadSpec) -> None:
    mesh = spec.add_mesh(name='pad_plate')
    mesh.make_plate([pad.rows, pad.cols])
    mesh.scale = [pad.rows * pad.pitch / 2, pad.cols * pad.pitch / 2, PAD_MESH_SCALE_Z]
    for finger in FINGERS:
        site = spec.site(f'{finger}_pad')
        if site is None:
            raise SceneError(f'{MODEL_FILE.name}: no site {finger}_pad')
        dist = spec.body(f'{finger}_dist_link')
        site_M = pin.SE3(pin.Quaternion(*site.quat).matrix(), np.array(site.pos))  # wxyz
        geom_M = site_M * pin.SE3(np.eye(3), np.array([0.0, 0.0, PAD_MESH_SCALE_Z]))
        geom = dist.add_geom(name=f'{finger}_pad', type=mujoco.mjtGeom.mjGEOM_MESH,
                             meshname='pad_plate', contype=0, conaffinity=0, group=1,
                             rgba=[0.9, 0.75, 0.2, 1])
        _set_pose(geom, geom_M)
        spec.add_sensor(name=f'{finger}_tactile', type=mujoco.mjtSensor.mjSENS_TACTILE,
                        objtype=mujoco.mjtObj.mjOBJ_MESH, objname='pad_plate',
                        reftype=mujoco.mjtObj.mjOBJ_GEOM, refname=f'{finger}_pad')


def _pad_layout(model: mujoco.MjModel, finger: str, pad: PadSpec) -> PadLayout:
    sensor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, f'{finger}_tactile')
    geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f'{finger}_pad')
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f'{finger}_pad')
    mesh = model.geom_dataid[geom]
    nvert = int(model.mesh_vertnum[mesh])
    if nvert != pad.rows * pad.cols or model.sensor_dim[sensor] != 3 * nvert:
        raise SceneError(f'pad {finger}: expected {pad.rows * pad.cols} taxels, the plate '
                         f'mesh has {nvert} vertices (sensor dim {model.sensor_dim[sensor]})')
    verts = model.mesh_vert[model.mesh_vertadr[mesh]:model.mesh_vertadr[mesh] + nvert]
    # vertex -> distal body frame -> pad (site) frame; both poses are body-relative.
    b_R_g = _mat(model.geom_quat[geom])
    p_body = model.geom_pos[geom] + verts @ b_R_g.T
    b_R_s = _mat(model.site_quat[site])
    p_pad = (p_body - model.site_pos[site]) @ b_R_s
    index = -np.ones((pad.rows, pad.cols), dtype=int)
    xy = np.zeros((pad.rows, pad.cols, 2))
    for k, (x, y, _) in enumerate(p_pad):
        i = int(round((pad.rows - 1) / 2 - x / pad.pitch))
        j = int(round((pad.cols - 1) / 2 - y / pad.pitch))
        if not (0 <= i < pad.rows and 0 <= j < pad.cols) or index[i, j] >= 0:
            raise SceneError(f'pad {finger}: taxel {k} at ({x:.4f}, {y:.4f}) m does not fit '
                             f'the {pad.rows}x{pad.cols} grid of pitch {pad.pitch}')
        index[i, j] = k
        xy[i, j] = (x, y)
    return PadLayout(finger, int(model.sensor_adr[sensor]), nvert, index, site, geom, xy)


def _mat(wxyz: np.ndarray) -> np.ndarray:
    out = np.zeros(9)
    mujoco.mju_quat2Mat(out, np.asarray(wxyz, dtype=float))
    return out.reshape(3, 3)


# --- scene ----------------------------------------------------------------------------------
def build_scene(objects: Sequence[str | Path | ObjectModel] = (),
                world_M_base: pin.SE3 | None = None,
                q_arm0: Sequence[float] | None = None,
                hand0: Mapping[str, float] | None = None,
                timestep: float = 0.001,
                hand: str | Path | HandConfig = 'barrett',
                model_file: str | Path | None = None,
                pedestal: bool = True,
                object_base: Path | None = None) -> Scene:
    """Build and compile a scene.

    objects: names in config/objects/, paths, or ObjectModel (placed at their world pose).
    world_M_base: pose of the arm base `base` in `world` (default 0.5 m pedestal).
    q_arm0: initial arm joints (rad, default the Panda ready pose); hand0: initial finger
    joints by name (rad, default 0). timestep: physics step (s).
    """
    if not (np.isfinite(timestep) and 0 < timestep <= 0.01):
        raise SceneError(f'timestep must be in (0, 0.01] s, got {timestep!r}')
    models = resolve_objects(objects, object_base)
    hand_cfg = hand if isinstance(hand, HandConfig) else load_hand_config(hand)
    world_M_base = DEFAULT_BASE if world_M_base is None else world_M_base
    q_arm0 = np.array(PANDA_READY if q_arm0 is None else q_arm0, dtype=float)
    if q_arm0.shape != (7,) or not np.all(np.isfinite(q_arm0)):
        raise SceneError(f'q_arm0: expected 7 finite joint angles, got {q_arm0.tolist()}')
    hand0 = {k: float(v) for k, v in (hand0 or {}).items()}
    bad = sorted(set(hand0) - set(HAND_JOINTS))
    if bad:
        raise SceneError(f'hand0: unknown hand joints {bad} (known: {", ".join(HAND_JOINTS)})')

    path = Path(model_file) if model_file is not None else MODEL_FILE
    spec = mujoco.MjSpec.from_file(str(path))
    spec.option.timestep = float(timestep)
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    link0 = spec.body('link0')
    _set_pose(link0, world_M_base)

    # floor, pedestal, light
    spec.add_texture(name='grid', type=mujoco.mjtTexture.mjTEXTURE_2D,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=256, height=256,
                     rgb1=[0.32, 0.34, 0.36], rgb2=[0.4, 0.42, 0.44])
    spec.add_material(name='floor', textures=['', 'grid'], texrepeat=[8, 8],
                      texuniform=True, reflectance=0.05)
    world = spec.worldbody
    world.add_geom(name='floor', type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05],
                   material='floor', contype=SCENE_CONTYPE, conaffinity=SCENE_CONAFFINITY,
                   condim=3, friction=list(OBJECT_FRICTION), solref=list(CONTACT_SOLREF),
                   solimp=list(CONTACT_SOLIMP))
    world.add_light(name='sun', pos=[0.5, -0.5, 3.0], dir=[-0.1, 0.1, -1.0],
                    diffuse=[0.7, 0.7, 0.7], castshadow=False)
    base_z = float(world_M_base.translation[2])
    if pedestal and base_z > 0.02:
        x, y = (float(v) for v in world_M_base.translation[:2])
        world.add_geom(name='pedestal', type=mujoco.mjtGeom.mjGEOM_BOX,
                       size=[0.12, 0.12, base_z / 2], pos=[x, y, base_z / 2],
                       rgba=[0.3, 0.3, 0.32, 1], contype=SCENE_CONTYPE,
                       conaffinity=SCENE_CONAFFINITY)

    _add_pads(spec, hand_cfg.pad)
    liftable_max = 0.30
    moving: list[tuple[str, str]] = []
    for i, obj in enumerate(models):
        moving += _add_object(spec, obj, liftable_max, 2 * i)

    model = spec.compile()
    _stop_solref(spec, model, models, timestep)
    excluded = _exclude_initial_overlaps(spec, model, models, world_M_base, q_arm0, hand0)
    model = spec.compile()
    return _index(model, models, world_M_base, q_arm0, hand0, hand_cfg, moving, excluded)


def _exclude_initial_overlaps(spec, model, models, world_M_base, q_arm0, hand0):
    """Exclude contacts that a box-tree model has by construction: between a non-free part
    and the world (a door standing on the floor) or a part of the same object that it
    touches or overlaps at the modelled configuration (a drawer inside its chest)."""
    data = mujoco.MjData(model)
    adr = [model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)]
           for j in ARM_JOINTS]
    data.qpos[adr] = q_arm0
    mujoco.mj_forward(model, data)
    object_of = {}
    for obj in models:
        for part in obj:
            object_of[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY,
                                        f'{obj.name}/{part.name}')] = obj.name
    pairs = set()
    for c in data.contact[:data.ncon]:
        b1, b2 = (int(model.geom_bodyid[c.geom[0]]), int(model.geom_bodyid[c.geom[1]]))
        if c.dist > 1e-4:
            continue
        free1 = b1 in object_of and model.body_dofnum[b1] == 6
        free2 = b2 in object_of and model.body_dofnum[b2] == 6
        if free1 or free2:
            continue
        same_object = b1 in object_of and b2 in object_of and object_of[b1] == object_of[b2]
        with_world = (b1 == 0 and b2 in object_of) or (b2 == 0 and b1 in object_of)
        if same_object or with_world:
            pairs.add(tuple(sorted((model.body(b1).name, model.body(b2).name))))
    for n1, n2 in sorted(pairs):
        spec.add_exclude(bodyname1=n1, bodyname2=n2)
    return sorted(pairs)


def _index(model, models, world_M_base, q_arm0, hand0, hand_cfg, moving, excluded) -> Scene:
    def jid(name):
        i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if i < 0:
            raise SceneError(f'model has no joint {name!r}')
        return i

    def aid(name):
        i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        if i < 0:
            raise SceneError(f'model has no actuator {name!r}')
        return i

    arm_j = [jid(j) for j in ARM_JOINTS]
    hand_qpos, hand_dof = {}, {}
    for name in ('f1_spread', 'f2_spread', 'f1_prox', 'f1_dist', 'f2_prox', 'f2_dist',
                 'f3_prox', 'f3_dist'):
        key = 'spread' if name == 'f1_spread' else name
        hand_qpos[key] = int(model.jnt_qposadr[jid(name)])
        hand_dof[key] = int(model.jnt_dofadr[jid(name)])
    hand_act = {h: tuple(aid(a) for a in joints) for h, joints in _HAND_MODEL_JOINTS.items()}
    sens = {n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, n)
            for n in ('ft_force', 'ft_torque')}
    object_joints = []
    for name, kind in moving:
        j = jid(name)
        object_joints.append(ObjectJoint(name, kind, j, int(model.jnt_qposadr[j]),
                                         int(model.jnt_dofadr[j])))
    free = {}
    for obj in models:
        for part in obj:
            bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f'{obj.name}/{part.name}')
            if model.body_dofnum[bid] == 6:
                free[f'{obj.name}/{part.name}'] = bid
    return Scene(
        model=model, objects=models, world_M_base=world_M_base, q_arm0=q_arm0,
        hand0=hand0, hand=hand_cfg,
        arm_qpos=np.array([model.jnt_qposadr[j] for j in arm_j]),
        arm_dof=np.array([model.jnt_dofadr[j] for j in arm_j]),
        arm_pos_act=np.array([aid(f'{j}_pos') for j in ARM_JOINTS]),
        arm_vel_act=np.array([aid(f'{j}_vel') for j in ARM_JOINTS]),
        hand_qpos=hand_qpos, hand_dof=hand_dof, hand_act=hand_act,
        ft_force_adr=int(model.sensor_adr[sens['ft_force']]),
        ft_torque_adr=int(model.sensor_adr[sens['ft_torque']]),
        ee_site=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, 'ee'),
        ft_site=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, 'ft_sensor'),
        pads={f: _pad_layout(model, f, hand_cfg.pad) for f in FINGERS},
        object_joints=object_joints, free_bodies=free, excluded_pairs=excluded)
