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


# --- the plan drawn into the scene (issue 13) -------------------------------------------------
def _door_plan():
    from physint_ros.core.planner import plan as make_plan
    from physint_ros.core.scenario import load_scenario
    scenario = load_scenario('door_handle_turn')
    model = scenario.object('office_door').model
    return model, make_plan(model, scenario.steps()[0])


def test_plan_markers_become_decorative_geoms_in_the_scene():
    """No GL needed: mjv_updateScene fills an MjvScene, the overlay appends one arrow geom
    per marker, from the marker's start point along its direction."""
    import mujoco
    import numpy as np
    from physint_ros.sim.overlay import add_marker_geoms, OverlayError
    from physint_ros.sim.scene import build_scene
    from physint_ros.viz.markers import plan_markers
    model, plan = _door_plan()
    scene = build_scene([model])
    data = scene.new_data()
    mujoco.mj_forward(scene.model, data)
    mjv = mujoco.MjvScene(scene.model, maxgeom=2000)
    mujoco.mjv_updateScene(scene.model, data, mujoco.MjvOption(), None, mujoco.MjvCamera(),
                           mujoco.mjtCatBit.mjCAT_ALL, mjv)
    before = mjv.ngeom
    specs = plan_markers(plan, model.world_M_object())
    assert add_marker_geoms(mujoco, mjv, specs) == len(specs) == 13
    assert mjv.ngeom == before + 13
    added = [mjv.geoms[i] for i in range(before, mjv.ngeom)]
    assert all(g.type == mujoco.mjtGeom.mjGEOM_ARROW for g in added)
    for geom, spec in zip(added, specs):
        assert np.allclose(geom.pos, spec.points[0], atol=1e-6)
        assert geom.size[2] == pytest.approx(spec.length, rel=1e-5)     # arrow length
        direction = np.subtract(spec.points[1], spec.points[0]) / spec.length
        assert np.allclose(np.asarray(geom.mat).reshape(3, 3)[:, 2], direction, atol=1e-5)
    small = mujoco.MjvScene(scene.model, maxgeom=before + 2)
    mujoco.mjv_updateScene(scene.model, data, mujoco.MjvOption(), None, mujoco.MjvCamera(),
                           mujoco.mjtCatBit.mjCAT_ALL, small)
    with pytest.raises(OverlayError, match='full'):
        add_marker_geoms(mujoco, small, specs)


@pytest.mark.skipif(BACKEND is None, reason='no offscreen GL backend')
def test_snapshot_with_the_plan_differs_only_near_the_plan_frames(tmp_path):
    import json
    from PIL import Image
    import numpy as np
    _, plan = _door_plan()
    plan_file = tmp_path / 'plan.json'
    plan_file.write_text(json.dumps(plan.to_dict()))           # as physint-plan prints it
    size = ('--width', '320', '--height', '240')
    env = {'MUJOCO_GL': BACKEND}
    plain, drawn, shown = tmp_path / 'plain.png', tmp_path / 'plan.png', tmp_path / 'show.png'
    for out, extra in ((plain, ()), (drawn, ('--plan', str(plan_file))),
                       (shown, ('--show-plan',))):
        proc = _run('door_handle_turn', str(out), *size, *extra, env=env)
        assert proc.returncode == 0, proc.stderr
    assert '13 plan geoms' in proc.stdout
    a, b = (np.asarray(Image.open(p)).astype(int) for p in (plain, drawn))
    changed = np.abs(a - b).sum(axis=2) > 30
    assert changed.any()
    assert changed.mean() < 0.05                  # only the arrows, not the whole frame
    rows, cols = np.nonzero(changed)
    assert np.ptp(rows) < 120 and np.ptp(cols) < 160     # in one region (the handle's)
    # --show-plan draws what --plan draws; pixel for pixel up to the GL driver's rasterizing
    # (a CI machine's EGL drew two renders of the same markers a few pixels apart)
    c = np.asarray(Image.open(shown)).astype(int)
    assert (np.abs(c - b).sum(axis=2) > 30).mean() < 0.1 * changed.mean()


def test_show_plan_gives_the_markers_of_the_plan_physint_plan_prints(tmp_path):
    """No GL: --show-plan plans the scenario's first step in the snapshot's own process;
    --plan reads physint-plan's JSON. Both must give the same marker records."""
    import json
    import numpy as np
    from physint_ros.cli.snapshot import _parser, load_plan_markers
    from physint_ros.sim.scenario_scene import resolve_scene
    _, plan = _door_plan()
    plan_file = tmp_path / 'plan.json'
    plan_file.write_text(json.dumps(plan.to_dict()))
    setup = resolve_scene('door_handle_turn')
    read, made = (load_plan_markers(_parser().parse_args(['door_handle_turn', 'x.png', *extra]),
                                    setup)
                  for extra in (('--plan', str(plan_file)), ('--show-plan',)))
    assert len(read) == len(made) == 13
    for r, m in zip(read, made):
        assert (r.ns, r.id, r.kind) == (m.ns, m.id, m.kind)
        assert np.allclose(r.points, m.points, atol=1e-9) and r.scale == m.scale


def test_snapshot_plan_for_an_object_not_in_the_scene_is_an_error(tmp_path):
    import json
    _, plan = _door_plan()
    data = plan.to_dict()
    data['object'] = 'kitchen_drawer'
    plan_file = tmp_path / 'plan.json'
    plan_file.write_text(json.dumps(data))
    proc = _run('door_handle_turn', str(tmp_path / 'x.png'), '--plan', str(plan_file),
                env={'MUJOCO_GL': BACKEND or 'egl'})
    assert proc.returncode in (1, 3) and 'Traceback' not in proc.stderr
    if proc.returncode == 1:
        assert "not in the scene" in proc.stderr
