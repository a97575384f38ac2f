"""object_model_server: the robot's knowledge of the objects (DESIGN.md, Architecture).

Loads the configured object models (a scenario, or a list of model names / paths with
optional world poses), and publishes

- `physint/objects/models` (std_msgs/String, ObjectModels JSON, latched): every model,
  placed at its *believed* world pose;
- `physint/objects/<name>/pose` (geometry_msgs/PoseStamped in `world`, at `pose_rate_hz`):
  the believed pose of each object frame O = the true world_M_object composed with a
  seeded random error bounded by `rotation_error_deg` and `translation_error_m`, drawn by
  core.episode.draw_believed_poses: the lockstep loop's draw for the same seed and bounds.

The true poses stay inside this node (and the emulator); nothing downstream sees them.
"""
from __future__ import annotations

from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from std_msgs.msg import String

from physint_msgs_py.convert import pose_stamped_msg
from physint_msgs_py.records import ObjectModels
from physint_ros.core.object_model import ObjectModel, ObjectModelError
from physint_ros.core.episode import believed_models, draw_believed_poses
from physint_ros.core.scenario import load_object_models, load_scenario, ScenarioError
from physint_ros.nodes.common import (check_startup_parameters, declare, now_s, positive,
                                      QOS_LATCHED, QOS_STATE, run_node, topic,
                                      validate_parameters)

NODE_NAME = 'object_model_server'


def load_configured_models(scenario: str, objects: list[str],
                           poses: list[float]) -> tuple[list[ObjectModel], object]:
    """The models to serve and the scenario (or None): a scenario wins over `objects`;
    `poses` is empty or 6 numbers (xyz, rpy) per object. Raises ValueError naming what
    is wrong."""
    if scenario:
        loaded = load_scenario(scenario)
        return loaded.models, loaded
    if not objects:
        raise ValueError(f'{NODE_NAME}: set parameter "scenario" or "objects"')
    return load_object_models(objects, poses), None


class ObjectModelServer(Node):

    def __init__(self):
        super().__init__(NODE_NAME)
        scenario = declare(self, 'scenario', '', 'scenario name (config/scenarios) or path; '
                           'its objects, poses and perception_error are used', read_only=True)
        objects = declare(self, 'objects', [''], 'object model names (config/objects) or '
                          'paths, used when scenario is empty', read_only=True)
        poses = declare(self, 'poses', [0.0], 'world pose per object: x y z roll pitch yaw '
                        '(6 numbers each); [] or [0.0] keeps the models\' poses',
                        read_only=True)
        declare(self, 'rotation_error_deg', -1.0, 'bound of the believed-pose rotation '
                'error (deg); < 0: the scenario\'s (0 without one)', maximum=180.0)
        declare(self, 'translation_error_m', -1.0, 'bound of the believed-pose translation '
                'error (m); < 0: the scenario\'s (0 without one)')
        declare(self, 'seed', -1, 'seed of the believed-pose error draw; < 0: the '
                'scenario\'s (0 without one)')
        declare(self, 'exact_error', False, 'apply the bounds as exact magnitudes (random '
                'axis and direction) instead of uniform up to them')
        declare(self, 'pose_rate_hz', 10.0, 'publish rate of objects/<name>/pose (Hz)',
                minimum=0.1, maximum=1000.0)
        declare(self, 'frame_id', 'world', 'frame of the published poses', read_only=True)
        self._rules = {'pose_rate_hz': positive}
        check_startup_parameters(self, self._rules)
        self.add_on_set_parameters_callback(
            lambda params: validate_parameters(self._rules, params))
        self.add_post_set_parameters_callback(self._after_set)

        objects = [o for o in objects if o]
        poses = [] if list(poses) == [0.0] else list(poses)
        try:
            self._models, self._scenario = load_configured_models(scenario, objects, poses)
        except (ScenarioError, ObjectModelError, FileNotFoundError) as err:
            raise ValueError(str(err)) from None
        self._frame_id = self.get_parameter('frame_id').value
        self._believed = self._draw_believed_poses()

        self._models_pub = self.create_publisher(String, topic('objects/models'), QOS_LATCHED)
        self._pose_pubs = {m.name: self.create_publisher(
            PoseStamped, topic(f'objects/{m.name}/pose'), QOS_STATE) for m in self._models}
        self._publish_models()
        self._timer = self.create_timer(1.0 / self.get_parameter('pose_rate_hz').value,
                                        self._publish_poses)
        self._publish_poses()
        self.get_logger().info(
            f'serving {", ".join(m.name for m in self._models)} (believed-pose error bound '
            f'{self._bounds()[0]:g} deg, {self._bounds()[1]:g} m, seed {self._seed()})')

    # --- configuration ---------------------------------------------------------------------
    def _bounds(self) -> tuple[float, float]:
        rot = self.get_parameter('rotation_error_deg').value
        trans = self.get_parameter('translation_error_m').value
        pe = self._scenario.perception_error if self._scenario is not None else None
        if rot < 0:
            rot = pe.rotation_deg if pe is not None else 0.0
        if trans < 0:
            trans = pe.translation_m if pe is not None else 0.0
        return float(rot), float(trans)

    def _seed(self) -> int:
        seed = self.get_parameter('seed').value
        if seed < 0:
            pe = self._scenario.perception_error if self._scenario is not None else None
            seed = pe.seed if pe is not None and pe.seed is not None else 0
        return int(seed)

    def _draw_believed_poses(self) -> dict:
        rot, trans = self._bounds()
        return draw_believed_poses(self._models, rot, trans, self._seed(),
                                   exact=self.get_parameter('exact_error').value)

    def _after_set(self, params) -> None:
        names = {p.name for p in params}
        if names & {'rotation_error_deg', 'translation_error_m', 'seed', 'exact_error'}:
            self._believed = self._draw_believed_poses()
            self._publish_models()
            self.get_logger().info(f'believed poses redrawn (bound {self._bounds()[0]:g} '
                                   f'deg, {self._bounds()[1]:g} m, seed {self._seed()})')
        if 'pose_rate_hz' in names:
            self._timer.timer_period_ns = int(1e9 / self.get_parameter('pose_rate_hz').value)
            self._timer.reset()

    # --- publishing ------------------------------------------------------------------------
    def _publish_models(self) -> None:
        models = [m.to_dict() for m in believed_models(self._models, self._believed)]
        record = ObjectModels(models=models, source_files=[m.source for m in self._models])
        self._models_pub.publish(String(data=record.to_json()))

    def _publish_poses(self) -> None:
        t = now_s(self)
        for name, pub in self._pose_pubs.items():
            pub.publish(pose_stamped_msg(self._believed[name], self._frame_id, t))


def main(args=None):
    # Latency does not matter here: the standard executor, not the experimental
    # EventsExecutor (one teardown hang seen in ~6 full test runs, not reproduced alone).
    return run_node(ObjectModelServer, args, executor='single')


if __name__ == '__main__':
    raise SystemExit(main())
