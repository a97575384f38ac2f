"""physint-snapshot: offscreen render of a scene (EGL / OSMesa), clear errors otherwise."""
import os
import subprocess
import sys

import pytest

from physint_ros.cli.snapshot import pick_backend

BACKEND = pick_backend()


def _run(*args, env=None):
    return subprocess.run([sys.executable, '-m', 'physint_ros.cli.snapshot', *args],
                          capture_output=True, text=True, timeout=120,
                          env={**os.environ, **(env or {})})


@pytest.mark.skipif(BACKEND is None, reason='no offscreen GL backend (install libegl1 or '
                                            'libosmesa6)')
@pytest.mark.parametrize('scene', ['office_door', 'door_handle_turn'])
def test_snapshot_renders_a_png(tmp_path, scene):
    from PIL import Image
    import numpy as np
    out = tmp_path / f'{scene}.png'
    proc = _run(scene, str(out), '--width', '320', '--height', '240',
                env={'MUJOCO_GL': BACKEND})
    assert proc.returncode == 0, proc.stderr
    pixels = np.asarray(Image.open(out))
    assert pixels.shape == (240, 320, 3)
    assert pixels.std() > 5.0                    # not a blank frame


def test_missing_gl_backend_is_a_clear_error(tmp_path):
    proc = _run('office_door', str(tmp_path / 'x.png'),
                env={'MUJOCO_GL': 'osmesa' if BACKEND != 'osmesa' else 'egl',
                     'LD_LIBRARY_PATH': '/nonexistent'})
    if proc.returncode == 0:
        pytest.skip('both EGL and OSMesa are installed here')
    assert proc.returncode == 3
    assert 'GL' in proc.stderr and 'Traceback' not in proc.stderr


def test_unknown_scene_and_viewer_without_display(tmp_path):
    proc = _run('no_such_scene', str(tmp_path / 'x.png'))
    assert proc.returncode in (1, 3) and 'Traceback' not in proc.stderr
    if proc.returncode == 1:
        assert 'neither a scenario' in proc.stderr
    env = {k: v for k, v in os.environ.items() if k not in ('DISPLAY', 'WAYLAND_DISPLAY')}
    proc = subprocess.run([sys.executable, '-m', 'physint_ros.cli.snapshot', 'office_door',
                           '--viewer'], capture_output=True, text=True, timeout=60, env=env)
    assert proc.returncode == 3 and 'display' in proc.stderr
