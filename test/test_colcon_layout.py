"""The ament_python layout works for `colcon build` + `ros2 run` (issue: package foundation).

colcon comes from PyPI inside the venv (colcon-common-extensions); the test builds into a
temp dir, checks lib/physint_ros/<node> for every node, the ament index entry, and starts
a node through the same lookup `ros2 run` does (get_package_prefix + lib/<pkg>/<exe>).
"""
import os
from pathlib import Path
import subprocess
import sys
import time

import pytest

from physint_ros.dds import localhost_env

REPO = Path(__file__).resolve().parent.parent
NODES = ['object_model_server', 'interaction_planner', 'grasp_controller', 'task_controller',
         'mujoco_emulator']


@pytest.fixture(scope='module')
def colcon_install(tmp_path_factory):
    colcon = Path(sys.executable).parent / 'colcon'
    if not colcon.exists():
        pytest.fail(f'colcon not found at {colcon}: `make venv` installs colcon-common-extensions')
    work = tmp_path_factory.mktemp('colcon')
    env = dict(os.environ, PATH=f'{colcon.parent}{os.pathsep}{os.environ.get("PATH", "")}')
    result = subprocess.run(
        [str(colcon), '--log-base', str(work / 'log'), 'build', '--paths', str(REPO),
         '--build-base', str(work / 'build'), '--install-base', str(work / 'install')],
        cwd=work, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    return work / 'install'


def test_every_node_is_installed_where_ros2_run_looks(colcon_install):
    lib = colcon_install / 'physint_ros' / 'lib' / 'physint_ros'
    for node in NODES:
        exe = lib / node
        assert exe.is_file() and os.access(exe, os.X_OK), f'missing executable {exe}'
        assert exe.read_text().startswith(f'#!{sys.executable}'), \
            f'{exe} must run on the venv python, not the system one'


def test_package_is_in_the_ament_index(colcon_install):
    marker = (colcon_install / 'physint_ros' / 'share' / 'ament_index' / 'resource_index'
              / 'packages' / 'physint_ros')
    assert marker.is_file()
    share = colcon_install / 'physint_ros' / 'share' / 'physint_ros'
    assert (share / 'package.xml').is_file()
    assert (share / 'config' / 'objects' / 'office_door.yaml').is_file()
    assert (share / 'config' / 'fastdds_localhost.xml').is_file()


def _installed_env(install: Path, domain_id: int) -> dict:
    site = next((install / 'physint_ros' / 'lib').glob('python3*/site-packages'))
    env = localhost_env(dict(os.environ), domain_id=domain_id)
    # What sourcing install/setup.bash does, keeping the venv (where the message packages
    # live) on AMENT_PREFIX_PATH: sourcing alone would replace it.
    env['AMENT_PREFIX_PATH'] = os.pathsep.join([str(install / 'physint_ros'), sys.prefix])
    env['PYTHONPATH'] = str(site)
    env.pop('PHYSINT_CONFIG_DIR', None)
    return env


def test_installed_package_finds_its_config_through_the_ament_index(colcon_install):
    env = _installed_env(colcon_install, domain_id=77)
    code = ('import physint_ros, physint_ros.resources as r; '
            'print(physint_ros.__file__); print(r.config_dir())')
    out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                         text=True, timeout=60, cwd=colcon_install)
    assert out.returncode == 0, out.stderr
    module_file, config = out.stdout.split()
    assert module_file.startswith(str(colcon_install)), 'imported the checkout, not the install'
    assert Path(config) == colcon_install / 'physint_ros' / 'share' / 'physint_ros' / 'config'


def test_ros2_run_lookup_starts_a_node_that_publishes(colcon_install):
    """`ros2 run physint_ros object_model_server` = get_package_prefix + lib/<pkg>/<exe>."""
    rclpy = pytest.importorskip('rclpy')
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    domain_id = 60 + os.getpid() % 20
    env = _installed_env(colcon_install, domain_id)
    lookup = ('from ament_index_python.packages import get_package_prefix; '
              'print(get_package_prefix("physint_ros"))')
    prefix = subprocess.run([sys.executable, '-c', lookup], env=env, capture_output=True,
                            text=True, timeout=60, check=True).stdout.strip()
    exe = Path(prefix) / 'lib' / 'physint_ros' / 'object_model_server'
    assert exe.is_file()
    proc = subprocess.Popen([str(exe), '--ros-args', '-p', 'scenario:=door_handle_turn'],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)
    os.environ['ROS_DOMAIN_ID'] = str(domain_id)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    try:
        node = rclpy.create_node('colcon_layout_probe', context=context)
        received = []
        qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         reliability=ReliabilityPolicy.RELIABLE)
        node.create_subscription(String, '/physint/objects/models', received.append, qos)
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        deadline = time.monotonic() + 30.0
        while not received and time.monotonic() < deadline and proc.poll() is None:
            executor.spin_once(timeout_sec=0.1)
        assert received, ('no objects/models from the installed node within 30 s; output:\n'
                          + (proc.stdout.read().decode() if proc.poll() is not None else ''))
        assert 'office_door' in received[0].data
    finally:
        proc.send_signal(2)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
        rclpy.try_shutdown(context=context)
