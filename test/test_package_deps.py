"""package.xml declares what the code imports (issue 13, packaging): every third-party
top-level module imported anywhere in physint_ros and physint_msgs_py (read with `ast`,
lazy imports included: test_package_layers.imported_modules) maps to a dependency key
that package.xml declares, or to a pip-only package that its comment names."""
import sys
from pathlib import Path
import xml.etree.ElementTree as ET

import pytest

from test_package_layers import imported_modules

REPO = Path(__file__).resolve().parent.parent
PACKAGES = ('physint_ros', 'physint_msgs_py')

#: top-level module -> rosdep key (ROS packages by their own name; Python libraries by the
#: rosdep key of their system package, or the pip key)
DEPENDS = {
    'rclpy': 'rclpy', 'rcl_interfaces': 'rcl_interfaces',
    'builtin_interfaces': 'builtin_interfaces', 'std_msgs': 'std_msgs',
    'std_srvs': 'std_srvs', 'geometry_msgs': 'geometry_msgs', 'sensor_msgs': 'sensor_msgs',
    'rosgraph_msgs': 'rosgraph_msgs', 'visualization_msgs': 'visualization_msgs',
    'diagnostic_msgs': 'diagnostic_msgs', 'ament_index_python': 'ament_index_python',
    'pinocchio': 'pinocchio', 'coal': 'coal',
    'numpy': 'python3-numpy', 'yaml': 'python3-yaml', 'matplotlib': 'python3-matplotlib',
    'PIL': 'python3-pil', 'tqdm': 'python3-tqdm', 'trimesh': 'python3-trimesh',
    'mujoco': 'python3-mujoco-pip',
}
#: top-level module -> pip package without a rosdep key (named in a package.xml comment)
PIP_ONLY = {'mcap_ros2': 'mcap-ros2-support', 'ray': 'ray'}
#: declared although no module of this branch imports it yet (the URDF/MJCF importer)
EXPECTED_EXTRA = {'python3-trimesh'}


def third_party_imports() -> dict[str, list[str]]:
    """top-level module -> the files importing it (stdlib and our own packages left out)."""
    found: dict[str, set[str]] = {}
    for package in PACKAGES:
        for path in sorted((REPO / package).rglob('*.py')):
            for _, module in imported_modules(path, REPO):
                top = (module or '').split('.')[0]
                if not top or top in PACKAGES or top in sys.stdlib_module_names:
                    continue
                found.setdefault(top, set()).add(str(path.relative_to(REPO)))
    return {k: sorted(v) for k, v in found.items()}


def declared() -> tuple[set[str], str]:
    """The dependency keys of package.xml (depend, exec_depend, build_depend) and the text
    of its comments."""
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    root = ET.parse(REPO / 'package.xml', parser).getroot()
    keys = {e.text.strip() for e in root
            if e.tag in ('depend', 'exec_depend', 'build_export_depend') and e.text}
    comments = ' '.join(e.text for e in root.iter() if e.tag is ET.Comment)
    return keys, comments


def test_every_third_party_import_is_declared_in_package_xml():
    imports = third_party_imports()
    unmapped = {m: files for m, files in imports.items() if m not in DEPENDS and m not in PIP_ONLY}
    assert not unmapped, f'add these modules to DEPENDS (or PIP_ONLY) and package.xml: {unmapped}'
    keys, comments = declared()
    missing = {m: DEPENDS[m] for m in imports if m in DEPENDS and DEPENDS[m] not in keys}
    assert not missing, f'package.xml lacks <exec_depend> for {missing}'
    unnamed = {m: PIP_ONLY[m] for m in imports if m in PIP_ONLY and PIP_ONLY[m] not in comments}
    assert not unnamed, f'package.xml does not name the pip-only packages {unnamed}'


def test_package_xml_declares_nothing_that_is_not_imported():
    imports = third_party_imports()
    keys, _ = declared()
    used = {DEPENDS[m] for m in imports if m in DEPENDS}
    assert keys - used <= EXPECTED_EXTRA, keys - used - EXPECTED_EXTRA


@pytest.mark.parametrize('module', ['visualization_msgs', 'diagnostic_msgs', 'mujoco',
                                    'matplotlib', 'pinocchio', 'numpy'])
def test_the_issue_13_dependencies_are_there(module):
    keys, _ = declared()
    assert module in third_party_imports()
    assert DEPENDS[module] in keys


def test_the_scan_sees_lazy_imports():
    imports = third_party_imports()
    assert 'physint_ros/cli/bench.py' in imports['ray']            # inside a function
    assert 'physint_ros/cli/snapshot.py' in imports['mujoco']
