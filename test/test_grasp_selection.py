"""Task-oriented grasp selection (004): clearance cost, null-space search, path, selection."""
import json
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest

from physint_ros.core.grasp_selection.candidates import BoxGraspGenerator, GraspCandidate, \
    top_candidate
from physint_ros.core.grasp_selection.collision import ArmGeometry, box_distance, \
    clearance_cost, CollisionScene, Obstacle, SafetyRadii
from physint_ros.core.grasp_selection.comfort import comfort_search, FlangeIK, \
    null_space_step
from physint_ros.core.grasp_selection.hand_geometry import HandGeometry
from physint_ros.core.grasp_selection.path import plan_path, PathConfig, resample
from physint_ros.core.grasp_selection.select import GraspSelector, Retreat, select_grasp
from physint_ros.core.kinematics import ArmKinematics, PANDA_READY
from physint_ros.core.object_model import load_object_model, object_model_from_dict
from physint_ros.core.se3 import se3_from_xyz_rpy

OBJECTS = Path(__file__).resolve().parent.parent / 'config' / 'objects'
WORLD_M_TEE_GOAL = se3_from_xyz_rpy([0.527, 0.36, 0.524], [0, 0, 0])
TEE_PLACE = Retreat((-1.0, 0.0, 0.0), 0.17)


@pytest.fixture(scope='module')
def selector():
    return GraspSelector()


@pytest.fixture(scope='module')
def tee_scene():
    def load(name):
        return load_object_model(OBJECTS / f'{name}.yaml')
    obstacles = [load('gs_table'), load('gs_pillar_a'), load('gs_pillar_b'),
                 load('gs_goal_box')]
    return load('gs_tee_object'), obstacles


# --- eq. 6-7 -------------------------------------------------------------------------------
class _SlideKin:
    """A one-joint 'arm' (prismatic along world x) with an `ee` frame, in the shape the
    collision scene expects from ArmKinematics."""

    def __init__(self):
        self.model = pin.Model()
        jid = self.model.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), 'slide')
        self.model.appendBodyToJoint(jid, pin.Inertia.FromSphere(1.0, 0.05), pin.SE3.Identity())
        self.model.addFrame(pin.Frame('ee', jid, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
        self.model.lowerPositionLimit[:] = -1.0
        self.model.upperPositionLimit[:] = 1.0
        self.lower = np.array([-1.0])
        self.upper = np.array([1.0])
        self.jid = jid

    def frame_id(self, name):
        return self.model.getFrameId(name)

    def within_limits(self, q, tol=1e-9):
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))


def test_clearance_cost_matches_a_hand_computed_case():
    """Two spheres (r = 0.05) on a slide, two box obstacles: eq. 7 by hand."""
    kin = _SlideKin()
    geom = pin.GeometryModel()
    ee = kin.frame_id('ee')
    for name, x in (('link_a', 0.0), ('link_b', 0.3)):
        geom.addGeometryObject(pin.GeometryObject(
            name, kin.jid, ee, pin.SE3(np.eye(3), np.array([x, 0, 0])), coal.Sphere(0.05)))
    arm = ArmGeometry(kin, geom)
    # obstacle 1: two parts (eq. 4-5 takes the nearest); obstacle 2: one box
    wall = Obstacle('wall', (('near', np.array([0.1, 1.0, 1.0]), se3_from_xyz_rpy([1.0, 0, 0],
                                                                                 [0, 0, 0])),
                             ('far', np.array([0.1, 1.0, 1.0]), se3_from_xyz_rpy([2.0, 0, 0],
                                                                                [0, 0, 0]))))
    post = Obstacle.box('post', [0.2, 0.2, 0.2], se3_from_xyz_rpy([0.0, 0.6, 0], [0, 0, 0]))
    delta = 1e-6
    scene = CollisionScene(arm, [wall, post], pin.SE3.Identity(),
                           SafetyRadii(arm=0.025, hand=0.025, object=0.025), delta)
    q = np.array([0.2])
    # link_a at x = 0.2, link_b at x = 0.5 (y = z = 0); the wall's near face at x = 0.95;
    # the post spans x in [-0.1, 0.1], y in [0.5, 0.7]: its nearest points are on an edge
    r = 0.05
    d_wall = [0.95 - 0.2 - r, 0.95 - 0.5 - r]
    d_post = [np.hypot(0.2 - 0.1, 0.5) - r, np.hypot(0.5 - 0.1, 0.5) - r]
    expected = sum(1.0 / (v ** 2 + delta) for v in d_wall + d_post)
    np.testing.assert_allclose(scene.min_distances(q), np.column_stack([d_wall, d_post]),
                               atol=1e-6)
    assert scene.cost(q) == pytest.approx(expected, rel=1e-6)
    # inside the safety radius of the wall: infinite; just outside: finite
    assert scene.cost(np.array([0.95 - 0.3 - 0.05 - 0.02])) == float('inf')
    assert np.isfinite(scene.cost(np.array([0.95 - 0.3 - 0.05 - 0.03])))
    assert not scene.is_valid(np.array([0.58]))
    assert scene.is_valid(np.array([0.55]))
    # the pure eq. 6-7 function
    assert clearance_cost(np.array([[0.1, np.inf]]), np.array([0.025]), 0.0) == \
        pytest.approx(100.0)
    assert clearance_cost(np.array([[0.02]]), np.array([0.025]), 0.0) == float('inf')


# --- eq. 8-9 -------------------------------------------------------------------------------
def test_null_space_step_keeps_the_flange_pose_and_moves_the_arm():
    kin = ArmKinematics()
    ik = FlangeIK(kin)
    base_M_e = pin.SE3(pin.rpy.rpyToMatrix(np.pi, 0.0, 0.3), np.array([0.5, 0.1, 0.15]))
    q0 = ik.solve(base_M_e, PANDA_READY)
    assert q0 is not None
    q = q0
    for _ in range(5):
        J = ik.jacobian(q)
        v = 0.05 * np.linalg.svd(J)[2][-1]
        q_next = null_space_step(ik, q, base_M_e, v, 0.05)
        err = pin.log6(ik.pose(q_next).actInv(base_M_e)).vector
        assert np.linalg.norm(err) < 1e-6
        assert np.linalg.norm(q_next - q) > 0.04          # the configuration changed
        q = q_next
    assert np.linalg.norm(q - q0) > 0.1


def test_comfort_search_returns_the_cheapest_visited_configuration():
    kin = ArmKinematics()
    ik = FlangeIK(kin)
    base_M_e = pin.SE3(pin.rpy.rpyToMatrix(np.pi, 0.0, 0.0), np.array([0.45, -0.1, 0.2]))
    goal = np.array([0.6, 0, 0, 0, 0, 0, 0])

    def cost(q):
        return float(np.sum((q - goal) ** 2))
    res = comfort_search(ik, base_M_e, cost, np.random.default_rng(3))
    assert res.found and len(res.visited) > 10
    assert res.cost_best == pytest.approx(min(res.costs))
    assert res.cost_best < res.cost0
    err = pin.log6(ik.pose(res.q_best).actInv(base_M_e)).vector
    assert np.linalg.norm(err) < 1e-6


# --- the path ------------------------------------------------------------------------------
class _Slot2D:
    """A 2-D configuration space with a wall at |q0| < 0.1 open only below q1 = -0.8."""

    lower = np.array([-1.0, -1.0])
    upper = np.array([1.0, 1.0])

    def is_valid(self, q):
        return bool(np.all(q >= self.lower) and np.all(q <= self.upper)
                    and not (abs(q[0]) < 0.1 and q[1] > -0.8))

    def cost(self, q):
        return 1.0 / (abs(q[0]) ** 2 + 1e-3) if self.is_valid(q) else float('inf')


def test_rrt_connect_finds_a_valid_path_around_a_wall():
    space = _Slot2D()
    res = plan_path(space, np.array([-0.5, 0.5]), np.array([0.5, 0.5]),
                    np.random.default_rng(0), PathConfig(max_iterations=3000))
    assert res.found and not res.direct
    np.testing.assert_allclose(res.path[0], [-0.5, 0.5])
    np.testing.assert_allclose(res.path[-1], [0.5, 0.5])
    assert all(space.is_valid(q) for q in resample(res.path, 0.002))
    assert np.isfinite(res.cost)
    direct = plan_path(space, np.array([-0.5, 0.5]), np.array([-0.3, -0.5]),
                       np.random.default_rng(0))
    assert direct.found and direct.direct


# --- candidates ------------------------------------------------------------------------------
def test_box_generator_fits_the_aperture_and_respects_the_support(tee_scene):
    obj, _ = tee_scene
    gen = BoxGraspGenerator()
    pool = gen.pool(obj, obj.world_M_object())
    assert len(pool) > 10
    assert all(c.width <= gen.hand.max_width + 1e-9 for c in pool)
    # on the table only grasps from above are proposed (a side grasp's palm is in the table)
    wMo = obj.world_M_object()
    assert all((wMo * c.oMh).rotation[2, 2] < -0.99 for c in pool)
    assert [c.score for c in pool] == sorted((c.score for c in pool), reverse=True)
    a = gen.candidates(obj, 10, np.random.default_rng(5), wMo)
    b = gen.candidates(obj, 10, np.random.default_rng(5), wMo)
    assert [c.label for c in a] == [c.label for c in b] and len(a) == 10
    assert top_candidate(a).score == a[0].score


# --- selection -------------------------------------------------------------------------------
def _pool_by_label(obj):
    return {c.label: c for c in BoxGraspGenerator().pool(obj, obj.world_M_object())}


def test_only_the_feasible_candidate_is_chosen(selector, tee_scene):
    """Two grasps near the centre of mass (the hand would be under the cubby's roof at
    the goal) and one at the stem's free end: only the last can place the T."""
    obj, obstacles = tee_scene
    pool = _pool_by_label(obj)
    labels = ['stem:power:+z:closey:r0:s+0.060', 'bar:power:+z:closex:r0:s+0.030',
              'stem:power:+z:closey:r0:s-0.090']
    candidates = [pool[k] for k in labels]
    res = select_grasp(obj, obj.name, WORLD_M_TEE_GOAL, obstacles, candidates,
                       rng=np.random.default_rng(1), selector=selector,
                       place_retreat=TEE_PLACE)
    assert res.success
    assert res.grasp.label == labels[2]
    assert res.breakdown() == {'ok': 1, 'ik_failed_pick': 0, 'ik_failed_place': 2,
                               'no_path': 0}
    assert res.path.shape[1] == 7 and len(res.path) > 2
    ok, why = selector.verify(res, obj, obj.name, WORLD_M_TEE_GOAL, obstacles)
    assert ok, why
    # the naive baseline takes the top-scoring candidate and fails at the place
    naive = select_grasp(obj, obj.name, WORLD_M_TEE_GOAL, obstacles, candidates,
                         rng=np.random.default_rng(1), selector=selector, naive=True,
                         place_retreat=TEE_PLACE)
    assert not naive.success and naive.candidates[0].status == 'ik_failed_place'
    record = json.loads(json.dumps(res.to_dict()))
    assert record['grasp']['label'] == labels[2] and record['breakdown']['ok'] == 1
    assert len(record['path']) == len(res.path) and record['hand_joint_targets']


def test_same_seed_same_selection(selector, tee_scene):
    obj, obstacles = tee_scene
    obj = obj.with_world_pose(se3_from_xyz_rpy([0.6, -0.25, 0.514], [0, 0, np.pi / 2]))
    pool = _pool_by_label(obj)
    candidates = [pool['stem:power:+z:closey:r180:s-0.060'],
                  pool['stem:power:+z:closey:r0:s-0.090'],
                  pool['stem:precision:+z:closey:r0:s-0.060']]
    runs = [select_grasp(obj, obj.name, WORLD_M_TEE_GOAL, obstacles, candidates,
                         rng=np.random.default_rng(42), selector=selector,
                         place_retreat=TEE_PLACE) for _ in range(2)]
    assert runs[0].success
    assert runs[0].grasp.label == runs[1].grasp.label
    np.testing.assert_array_equal(runs[0].path, runs[1].path)
    assert [c.total for c in runs[0].candidates] == [c.total for c in runs[1].candidates]
    assert [c.status for c in runs[0].candidates] == [c.status for c in runs[1].candidates]


def test_bad_inputs_are_reported(selector, tee_scene):
    obj, obstacles = tee_scene
    with pytest.raises(TypeError, match='rng'):
        select_grasp(obj, obj.name, WORLD_M_TEE_GOAL, obstacles, rng=0, selector=selector)
    with pytest.raises(ValueError, match='no object'):
        select_grasp([obj], 'nope', WORLD_M_TEE_GOAL, obstacles, rng=np.random.default_rng(0),
                     selector=selector)
    with pytest.raises(ValueError, match='object_may_touch'):
        select_grasp(obj, obj.name, WORLD_M_TEE_GOAL, obstacles, [], rng=np.random.default_rng(0),
                     selector=selector, object_may_touch=['ghost'])
    with pytest.raises(ValueError, match='width'):
        HandGeometry.from_config().finger_boxes('cylindrical_power', 0.05)
    box = object_model_from_dict({'name': 'b', 'parts': [{'name': 'p',
                                                         'size': [0.02, 0.02, 0.02]}]})
    res = select_grasp(box, 'b', WORLD_M_TEE_GOAL, [], [], rng=np.random.default_rng(0),
                       selector=selector)
    assert not res.success and res.candidates == []
    assert isinstance(GraspCandidate(pin.SE3.Identity(), 'cylindrical_power').oMe(
        pin.SE3.Identity()), pin.SE3)


def test_handover_leaves_the_handle_to_the_person(selector):
    """004 Table II: the person's hand zone around the handle is an obstacle for the robot
    (the tool itself may enter it), so a handle grasp fails and a shaft grasp is chosen."""
    def load(name):
        return load_object_model(OBJECTS / f'{name}.yaml')
    tool, table, person = load('gs_screwdriver'), load('gs_table'), load('gs_person')
    world_M_goal = se3_from_xyz_rpy([0.55, 0.40, 0.85], [0.0, 0.0, -np.pi / 2])
    pool = _pool_by_label(tool)
    candidates = [pool['handle:power:+z:closey:r0:s+0.030'],
                  pool['shaft:power:+z:closey:r0:s+0.030']]
    res = select_grasp(tool, tool.name, world_M_goal, [table, person], candidates,
                       rng=np.random.default_rng(2), selector=selector,
                       object_may_touch=['gs_person/hand_zone'])
    assert res.success and res.grasp.part == 'shaft'
    assert res.candidates[0].status == 'ik_failed_place'
    oMe = res.grasp.oMe(selector.hand.posture_eMh(res.grasp.posture))
    handle = tool.part('handle')
    clear = min(box_distance(b.size, world_M_goal * oMe * b.eM_box, handle.size,
                             world_M_goal * tool.object_M_part('handle'))
                for b in selector.hand.boxes(res.grasp.posture, res.grasp.width))
    assert clear >= 0.02
    ok, why = selector.verify(res, tool, tool.name, world_M_goal, [table, person],
                              ['gs_person/hand_zone'])
    assert ok, why


# --- the believed scene made consistent (support.py) --------------------------------------------
def test_fit_normal_keeps_the_believed_tilt_only_about_the_line_through_the_points():
    from physint_ros.core.grasp_selection.support import fit_normal
    a = np.radians(3.0)
    n0 = np.array([np.sin(a), 0.0, np.cos(a)])             # tilted 3 deg about world y
    # two points along x: the plane through them cannot tilt about y -> level normal
    np.testing.assert_allclose(fit_normal(n0, [np.zeros(3), np.array([0.5, 0, 0])]),
                               [0, 0, 1], atol=1e-12)
    # two points along y: the tilt about y is free, the believed one is kept
    np.testing.assert_allclose(fit_normal(n0, [np.zeros(3), np.array([0, 0.5, 0])]), n0,
                               atol=1e-12)
    # one point: any normal fits, the believed one is kept
    np.testing.assert_allclose(fit_normal(n0, [np.zeros(3)]), n0, atol=1e-12)


def test_move_onto_plane_and_stand_on_plane_by_hand():
    from physint_ros.core.grasp_selection.support import move_onto_plane, stand_on_plane
    up = np.array([0.0, 0.0, 1.0])
    # a 4 cm slab, top believed at z = 0 and tilted 3 deg about x, moved onto z = 0.02:
    # level, its top-face point under (0.1, 0.2) at z = 0.02, centre 2 cm below it
    slab = pin.SE3(pin.exp3(np.array([np.radians(3.0), 0, 0])), np.array([0, 0, -0.02]))
    moved = move_onto_plane(slab, [0.8, 1.4, 0.04], up, np.array([0.1, 0.2, 0.02]))
    np.testing.assert_allclose(moved.rotation, np.eye(3), atol=1e-12)
    assert moved.translation[2] == pytest.approx(0.0, abs=1e-12)
    # the pivot (top-face point nearest (0.1, 0.2, .)) keeps its x, y: the slab does not
    # slide sideways under the object (cos 3 deg: 0.2 mm over the 0.2 m arm)
    assert abs(moved.translation[1]) < 2e-3
    # a 14 cm block believed sunk 1 cm and tilted 4 deg about x, stood up on z = 0.5:
    # bottom centre (0.55, -0.25 + 0.07 sin 4deg, 0.5), centre 7 cm above it
    block = pin.SE3(pin.exp3(np.array([np.radians(4.0), 0, 0])), np.array([0.55, -0.25, 0.56]))
    stood = stand_on_plane(block, [0.026, 0.06, 0.14], up, up, np.array([0, 0, 0.5]))
    np.testing.assert_allclose(stood.rotation @ [0, 0, 1], up, atol=1e-12)
    np.testing.assert_allclose(stood.translation,
                               [0.55, -0.25 + 0.07 * np.sin(np.radians(4.0)), 0.57],
                               atol=1e-12)
    # the turn is the smallest one: no yaw added
    x = stood.rotation[:, 0]
    assert np.degrees(np.arctan2(x[1], x[0])) == pytest.approx(0.0, abs=1e-9)


def test_consistent_scene_rests_the_block_on_a_table_through_both_bottoms():
    from physint_ros.core.grasp_selection.support import consistent_scene, SupportConfig, \
        top_face, bottom_centre, root_box
    table = load_object_model(OBJECTS / 'gs_table.yaml')
    block = load_object_model(OBJECTS / 'pp_block.yaml')
    tilt = pin.exp3(np.array([np.radians(2.0), np.radians(-1.5), 0.0]))
    table_b = table.with_world_pose(pin.SE3(tilt, np.array([0.62, 0.0, 0.492])))
    sunk = pin.SE3(pin.exp3(np.array([0.0, np.radians(3.0), 0.0])),
                   np.array([0.55, -0.25, 0.555]))               # 1.5 cm into the table
    block_b = block.with_world_pose(sunk)
    goal = se3_from_xyz_rpy([0.50, 0.25, 0.57], [0, 0, np.pi / 2])
    c = consistent_scene(block_b, goal, [table_b], SupportConfig(own_up_weight=0.5))
    assert len(c.notes) == 2 and 'gs_table/top' in c.notes[0]
    t_size, t_M = root_box(c.obstacles[0], c.obstacles[0].world_M_object())
    n, p = top_face(t_size, t_M)
    b_size, b_M = root_box(c.obj, c.obj.world_M_object())
    # both bottoms on the fitted top plane
    assert float(np.dot(bottom_centre(b_size, b_M) - p, n)) == pytest.approx(0.0, abs=1e-9)
    g_size, g_M = root_box(block, goal)
    assert float(np.dot(bottom_centre(g_size, g_M) - p, n)) == pytest.approx(0.0, abs=1e-9)
    # the block's up is halfway between its believed up and the fitted normal
    own_up = sunk.rotation[:, 2]
    half = (own_up + n) / np.linalg.norm(own_up + n)
    np.testing.assert_allclose(b_M.rotation[:, 2], half, atol=1e-9)
    # nothing to stand on: the scene is left as believed
    far = block.with_world_pose(se3_from_xyz_rpy([0.55, -0.25, 0.9], [0, 0, 0]))
    c = consistent_scene(far, goal, [table_b])
    assert c.notes == [] and c.obj is far and c.obstacles[0] is table_b


def test_the_carried_object_keeps_beside_from_an_obstacle_that_is_no_support():
    """A carried 10 cm box on the slide, 1 cm over a table it stands on at pick (exempt
    there: a support) and a post ahead: from the post it keeps SafetyRadii.beside (2.5 cm,
    as the arm does), from the table its own 5 mm at pick (it must come close to a
    support) and `beside` in a transfer."""
    kin = _SlideKin()
    arm = ArmGeometry(kin, pin.GeometryModel())
    block = object_model_from_dict({'name': 'block', 'pose': {'xyz': [0, 0, 0],
                                                              'rpy': [0, 0, 0]},
                                    'parts': [{'name': 'b', 'size': [0.1, 0.1, 0.1]}]})
    table = Obstacle.box('table', [2.0, 1.0, 0.1], se3_from_xyz_rpy([0, 0, -0.11], [0, 0, 0]))
    post = Obstacle.box('post', [0.1, 0.1, 0.1], se3_from_xyz_rpy([0.5, 0, 0], [0, 0, 0]))

    def scene(exempt):
        return CollisionScene(arm, [table, post], pin.SE3.Identity(), SafetyRadii(),
                              obj=block, eMo=pin.SE3.Identity(), exempt=exempt)
    carried = scene({'pick': {('b', 'table', 'table')}})
    np.testing.assert_allclose(carried.rho['pick'], [[0.005, 0.025]])
    # the post's face 0.4 - q from the block's: 1.5 cm is inside beside, 3 cm is not
    assert not carried.is_valid(np.array([0.385]), 'pick')
    assert carried.is_valid(np.array([0.37]), 'pick')
    # in a transfer between two lifts the table is no support: 1 cm over it is too close
    np.testing.assert_allclose(carried.rho['transfer'], [[0.025, 0.025]])
    assert carried.is_valid(np.array([0.0]), 'free')
    assert not carried.is_valid(np.array([0.0]), 'transfer')
    # the table no support: it gets beside too, and 1 cm over it is too close
    assert not scene({}).is_valid(np.array([0.0]))
    assert SafetyRadii().of('arm', support=False) == SafetyRadii().arm
