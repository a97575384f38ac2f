"""physint-plan (DESIGN.md, CLI): JSON on stdout, one-line errors with exit status 2."""
import json
import os
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

from physint_msgs_py.records import PhysicalInteractionTask, TaskRequest
from physint_ros.cli.plan import main
from physint_ros.core.object_model import load_object_model
from physint_ros.core.planner import plan

REPO = Path(__file__).resolve().parent.parent
REQUIRED = ('class', 'preshape', 'hand_posture', 'grasp_frame', 'task_frame', 'Sc', 'Sf',
            'v_ref', 'f_ref', 'limits')


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_door_handle_plan_as_json(capsys, config_dir):
    code, out, err = _run(capsys, str(config_dir / 'objects' / 'office_door.yaml'), 'handle',
                          'turn', '--sense', '-', '--hand', 'barrett')
    assert code == 0 and err == ''
    data = json.loads(out)
    for key in REQUIRED:
        assert key in data
    assert data['class'] == 'door_handle' and data['preshape'] == 'hook_power'
    assert data['hand_posture'] == 'hook_power'
    # the palm's centre 25 mm off the handle's, its edge 30 mm off the door face, and 15 mm
    # along the handle away from its pivot (the palm's outer edge at the handle's end)
    np.testing.assert_allclose(data['grasp_frame']['xyz'], [0.305, -0.095, 0.06], atol=1e-12)
    np.testing.assert_allclose(np.array(data['grasp_frame']['R'])[:, 2], [0, 0, -1],
                               atol=1e-12)
    assert set(data['task_frame']) == {'xyz', 'R'}
    assert data['Sc'] == [1, 1, 1, 1, 0, 1] and data['Sf'] == [0] * 6
    assert data['limits']['force_cap_N'] == 15.0
    # exactly the record the library returns
    model = load_object_model(config_dir / 'objects' / 'office_door.yaml')
    expected = plan(model, TaskRequest(object='office_door', part='handle', action='turn',
                                       sense='-', hand='barrett'))
    assert PhysicalInteractionTask.from_dict(data) == expected


def test_model_by_name_and_every_option(capsys):
    code, out, _ = _run(capsys, 'chest_of_drawers', 'handle_top', 'push', '--hand',
                        'parallel_jaw', '--task-frame', 'joint_axis', '--planner', 'barrett4')
    assert code == 0
    data = json.loads(out)
    assert (data['planner'], data['task_frame_placement']) == ('barrett4', 'joint_axis')
    assert data['hand_posture'] == 'precision'
    assert data['v_ref'][2] > 0
    code, out, _ = _run(capsys, 'sliding_cabinet.yaml', 'handle_left', 'push', '--sense-unknown',
                        '--hand', 'ideal')
    assert code == 0 and json.loads(out)['preshape'] == 'cylindrical_precision'
    code, out, _ = _run(capsys, 'control_panel', 'slider', 'move', '--direction', '1,0,0')
    assert code == 0 and json.loads(out)['direction'] == [1.0, 0.0, 0.0]


def test_negative_direction_is_not_mistaken_for_an_option(capsys):
    code, out, err = _run(capsys, 'office_door', 'handle', 'push', '--direction', '0,-1,0')
    assert code == 0, err
    code, out, err = _run(capsys, 'control_panel', 'slider', 'move', '--direction', '-1,0,0')
    assert code == 0, err
    assert json.loads(out)['direction'] == [-1.0, 0.0, 0.0]
    code, out, err = _run(capsys, 'office_door', 'handle', 'push', '--direction=-0.5,-1,0')
    assert code == 0, err
    np.testing.assert_allclose(json.loads(out)['direction'], np.array([-0.5, -1, 0]) / 1.25 ** 0.5)


@pytest.mark.parametrize('argv, message', [
    (['office_door', 'knob', 'turn'], "office_door: no part 'knob' for action 'turn' "
                                      "(parts: door, handle)"),
    (['office_door', 'door', 'turn'], "class 'door' has no actions"),
    (['office_door', 'handle', 'lift'], "class 'door_handle' allows only turn, push"),
    (['office_door', 'handle', 'twist'], 'unknown action'),
    (['no_such_model.yaml', 'handle', 'turn'], "no objects file 'no_such_model.yaml'"),
    (['office_door', 'handle', 'turn', '--direction', '1,0'], 'argument --direction: expected '
                                                              'three numbers X,Y,Z'),
    (['office_door', 'handle', 'turn', '--direction', 'a,b,c'], 'argument --direction'),
    (['office_door', 'handle', 'turn', '--direction', '0,0,0'], 'must be a non-zero vector'),
    (['office_door', 'handle', 'turn', '--direction', 'nan,0,1'], 'argument --direction'),
    (['office_door', 'handle', 'turn', '--sense', 'up'], 'argument --sense: invalid choice'),
    (['office_door', 'handle', 'turn', '--hand', 'robotiq'], 'argument --hand: invalid choice'),
    (['office_door', 'handle', 'turn', '--sense', '+'], 'cannot move in the + sense'),
    (['office_door', 'handle', 'turn', '--sense', '-', '--sense-unknown'], 'contradict'),
    (['office_door', 'handle'], 'the following arguments are required: action'),
    (['office_door', 'handle', 'turn', '--bogus'], 'unrecognized arguments: --bogus'),
])
def test_bad_input_is_one_line_on_stderr_with_status_2(capsys, argv, message):
    code, out, err = _run(capsys, *argv)
    assert code == 2
    assert out == ''
    assert err.count('\n') == 1 and err.startswith('physint-plan: error: ')
    assert message in err
    assert 'Traceback' not in err


def test_invalid_model_file_names_the_file(capsys, tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('name: bad\nparts:\n  - {name: a, size: [1, 0, 1]}\n')
    code, _, err = _run(capsys, str(bad), 'a', 'lift')
    assert code == 2
    assert f"{bad}: part 'a'.size: every extent must be > 0" in err


def test_console_script_in_a_subprocess(tmp_path):
    exe = Path(sys.executable).parent / 'physint-plan'
    if not exe.exists():
        exe = REPO / '.venv' / 'bin' / 'physint-plan'
    env = {**os.environ, 'PYTHONWARNINGS': 'ignore'}
    ok = subprocess.run([str(exe), 'office_door', 'handle', 'turn', '--sense', '-'],
                        capture_output=True, text=True, timeout=60, env=env, cwd=tmp_path)
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)['preshape'] == 'hook_power'
    bad = subprocess.run([str(exe), 'office_door', 'knob', 'turn'], capture_output=True,
                         text=True, timeout=60, env=env, cwd=tmp_path)
    assert bad.returncode == 2 and bad.stdout == ''
    assert bad.stderr.splitlines() == ["physint-plan: error: office_door: no part 'knob' for "
                                       "action 'turn' (parts: door, handle)"]


def test_a_grasp_the_hand_cannot_make_is_one_line_naming_the_posture(capsys, tmp_path):
    """A 15 cm liftable box: wider than even the Barrett's lift postures open."""
    path = tmp_path / 'wide_box.yaml'
    path.write_text('name: wide_box\npose: {xyz: [0.55, 0.0, 0.0]}\nparts:\n'
                    '  - {name: box, size: [0.15, 0.15, 0.12], pose: {xyz: [0, 0, 0.835]}}\n')
    code, out, err = _run(capsys, str(path), 'box', 'lift', '--hand', 'barrett')
    assert code == 2 and out == '' and err.count('\n') == 1
    assert ("cannot make the cylindrical_power grasp: posture 'lift_power': the part is "
            "150 mm wide along X_G, wider than its 100 mm opening") in err
