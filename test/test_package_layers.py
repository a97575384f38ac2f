"""The layers of DESIGN.md (Architecture) hold in the source, read with `ast`.

- physint_msgs_py is the bottom layer: no module of it imports physint_ros.
- The core (physint_ros/core) and the emulator (physint_ros/sim) never import rclpy; the
  core never imports mujoco or the layers above it (sim, nodes, cli).
- The marker and diagnostic records (physint_ros/viz) import neither rclpy nor mujoco nor
  the sim, nodes or cli layers.

Every import statement counts, at module level or inside a function, class or `if` (lazy
imports included); relative imports are resolved against the module's package.
"""
import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix('').parts)
    if parts[-1] == '__init__':
        parts.pop()
    return '.'.join(parts)


def imported_modules(path: Path, root: Path = REPO) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in the file, at any nesting depth."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = _module_name(path, root)
    if path.name != '__init__.py':
        package = package.rpartition('.')[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.extend((node.lineno, alias.name) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split('.')
                base = base[:len(base) - (node.level - 1)]
                module = '.'.join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            found.append((node.lineno, module))
            # `from physint_ros import core` imports physint_ros.core
            found.extend((node.lineno, f'{module}.{alias.name}') for alias in node.names)
        elif isinstance(node, ast.Call) and getattr(node.func, 'attr', getattr(
                node.func, 'id', None)) in ('import_module', '__import__'):
            if node.args and isinstance(node.args[0], ast.Constant):
                found.append((node.lineno, str(node.args[0].value)))
    return found


def _violations(folder: str, forbidden: tuple[str, ...], root: Path = REPO) -> list[str]:
    files = sorted((root / folder).rglob('*.py'))
    assert files, f'no Python files under {folder}'
    bad = []
    for path in files:
        for line, module in imported_modules(path, root):
            if any(module == f or module.startswith(f + '.') for f in forbidden):
                bad.append(f'{path.relative_to(root)}:{line} imports {module}')
    return sorted(set(bad))


@pytest.mark.parametrize('folder, forbidden', [
    ('physint_msgs_py', ('physint_ros',)),
    ('physint_ros/core', ('rclpy', 'mujoco', 'physint_ros.sim', 'physint_ros.nodes',
                          'physint_ros.cli')),
    ('physint_ros/sim', ('rclpy', 'physint_ros.nodes', 'physint_ros.cli')),
    # marker and diagnostic records: plain data, unit-testable without a graph or MuJoCo
    ('physint_ros/viz', ('rclpy', 'mujoco', 'physint_ros.sim', 'physint_ros.nodes',
                         'physint_ros.cli')),
])
def test_layer_does_not_import_the_layers_above(folder, forbidden):
    assert _violations(folder, forbidden) == []


def test_the_checker_sees_function_level_and_relative_imports(tmp_path):
    pkg = tmp_path / 'physint_msgs_py'
    pkg.mkdir()
    (pkg / '__init__.py').write_text('')
    (pkg / 'lazy.py').write_text(
        'import json\n'
        'def f():\n'
        '    if True:\n'
        '        from physint_ros.core.se3 import quat_xyzw\n'
        '    import rclpy.node\n'
        'from . import strict\n')
    assert _violations('physint_msgs_py', ('physint_ros',), tmp_path) == [
        'physint_msgs_py/lazy.py:4 imports physint_ros.core.se3',
        'physint_msgs_py/lazy.py:4 imports physint_ros.core.se3.quat_xyzw']
    assert _violations('physint_msgs_py', ('rclpy',), tmp_path) == [
        'physint_msgs_py/lazy.py:5 imports rclpy.node']
    assert (6, 'physint_msgs_py.strict') in imported_modules(pkg / 'lazy.py', tmp_path)
