"""ament_python package physint_ros (with its message layer physint_msgs_py).

`colcon build` installs the node executables into lib/physint_ros (setup.cfg) so that
`ros2 run physint_ros <node>` finds them; `pip install -e .` gives the same console
scripts on PATH inside a virtual environment.
"""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'physint_ros'

# One console script per ROS node (DESIGN.md, Running it) and per command-line tool.
NODES = {
    'object_model_server': 'physint_ros.nodes.object_model_server:main',
    'interaction_planner': 'physint_ros.nodes.interaction_planner:main',
    'grasp_controller': 'physint_ros.nodes.grasp_controller:main',
    'task_controller': 'physint_ros.nodes.task_controller:main',
    'mujoco_emulator': 'physint_ros.nodes.mujoco_emulator:main',
}
TOOLS = {
    'physint-plan': 'physint_ros.cli.plan:main',
    'physint-run': 'physint_ros.cli.run:main',
    'physint-topic': 'physint_ros.cli.topic:main',
    'physint-bench': 'physint_ros.cli.bench:main',
    'physint-snapshot': 'physint_ros.cli.snapshot:main',
    'physint-import': 'physint_ros.cli.import_model:main',
}


def _config_files():
    """data_files entries installing config/<sub>/* under share/physint_ros/config/<sub>."""
    entries = [(f'share/{PACKAGE}/config', glob('config/*.xml') + glob('config/*.yaml'))]
    for sub in ('objects', 'hands', 'scenarios', 'params'):
        entries.append((f'share/{PACKAGE}/config/{sub}', glob(f'config/{sub}/*.yaml')))
    return entries


setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'bench']),
    package_data={'physint_ros': ['models/*.xml', 'models/*.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        *_config_files(),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='physint developers',
    maintainer_email='dev@physint.invalid',
    description='Task-oriented grasp and compliant physical interaction for ROS 2 Jazzy',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [f'{name} = {target}' for name, target in {**NODES, **TOOLS}.items()],
    },
)
