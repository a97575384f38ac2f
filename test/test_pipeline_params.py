"""One assembly: the controller nodes run the in-process pipeline's parameters.

The grasp_controller and task_controller processes are started exactly as physint-run
starts them (cli.supervisor.node_argv: the params files, the scenario's sensor set); their
parameter servers, read through the standard rcl_interfaces services across processes,
must hold the values core.pipeline.PipelineParams gives the lockstep loop."""
from __future__ import annotations

from pathlib import Path

import pytest
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import GetParameters, ListParameters

from physint_ros import procs
from physint_ros.cli.supervisor import node_argv
from physint_ros.core.episode import Episode
from physint_ros.core.pipeline import GROUP_NODE, PipelineParams
from physint_ros.core.scenario import load_scenario
from physint_ros.dds import localhost_env
from ros_helpers import file_domain, Graph

DOMAIN = file_domain(60, 20)
# the pipeline's parameters that are not in a core group, by the node that holds them
PLAIN = {'sensor_set': 'grasp_controller', 'ft_cutoff_hz': 'grasp_controller',
         'tare_samples': 'grasp_controller', 'estimate_rate_hz': 'grasp_controller'}


def _value(v):
    return {ParameterType.PARAMETER_BOOL: lambda: v.bool_value,
            ParameterType.PARAMETER_INTEGER: lambda: v.integer_value,
            ParameterType.PARAMETER_DOUBLE: lambda: v.double_value,
            ParameterType.PARAMETER_STRING: lambda: v.string_value}.get(v.type, lambda: None)()


def _call(graph: Graph, client, request, attempts: int = 3):
    """The service's answer. `service_is_ready` means the request path is matched, not
    yet the response path: a request sent at once can lose its answer (once in a
    clean-clone run, 2026-12-21), so a call not answered in 5 s is sent again."""
    assert graph.wait_for(client.service_is_ready, 30.0), client.srv_name
    for _ in range(attempts):
        future = client.call_async(request)
        if graph.wait_for(future.done, 5.0):
            return future.result()
        client.remove_pending_request(future)
    raise AssertionError(f'{client.srv_name}: no answer to {attempts} calls of 5 s')


def test_params_files_and_overrides(tmp_path: Path):
    default = PipelineParams.from_params_files()
    assert default.ft_cutoff_hz == 30.0 and default.sensor_set == 'ft_tactile'
    assert default.group('estimator')['tactile_threshold_kpa'] == 5.0   # the core's default
    (tmp_path / 'grasp_controller.yaml').write_text(
        'grasp_controller:\n  ros__parameters:\n    ft_cutoff_hz: 45.0\n'
        '    grasp:\n      gain: 2.5\n')
    (tmp_path / 'task_controller.yaml').write_text(
        'task_controller:\n  ros__parameters:\n    task.lateral_gain: 0.004\n')
    p = PipelineParams.from_params_files(tmp_path, sensor_set='ft')
    assert (p.ft_cutoff_hz, p.sensor_set) == (45.0, 'ft')
    assert p.group('grasp')['gain'] == 2.5 and p.group('task')['lateral_gain'] == 0.004
    assert p.effective()['grasp.gain'] == 2.5
    with pytest.raises(ValueError, match=r"unknown estimator parameter\(s\) \['pad_stiffness"):
        PipelineParams(estimator={'pad_stiffness_kpa_per_mm': 40.0})   # a hand property
    with pytest.raises(ValueError, match='no grasp_controller.ros__parameters'):
        (tmp_path / 'grasp_controller.yaml').write_text('other: {}\n')
        PipelineParams.from_params_files(tmp_path)


def test_controller_nodes_report_the_pipeline_parameters(tmp_path: Path):
    scenario = load_scenario('door_handle_turn')

    class Args:
        wall_clock = True
        sensor_set = None
        episode = Episode(scenario)

    env = localhost_env({**__import__('os').environ, 'PYTHONUNBUFFERED': '1'}, DOMAIN)
    children = [procs.start(n, node_argv(n, scenario, Args, {}), env, tmp_path)
                for n in ('grasp_controller', 'task_controller')]
    graph = Graph(DOMAIN)
    try:
        expected = PipelineParams.from_params_files().with_sensor_set(
            scenario.sensor_set).effective()
        reported: dict[str, object] = {}
        for node in ('grasp_controller', 'task_controller'):
            names = _call(graph, graph.node.create_client(
                ListParameters, f'/{node}/list_parameters'), ListParameters.Request()
                ).result.names
            mine = [k for k in expected
                    if PLAIN.get(k, GROUP_NODE.get(k.split('.')[0])) == node]
            missing = sorted(set(mine) - set(names))
            assert not missing, f'{node} does not declare {missing}'
            values = _call(graph, graph.node.create_client(
                GetParameters, f'/{node}/get_parameters'),
                GetParameters.Request(names=mine)).values
            reported.update({k: _value(v) for k, v in zip(mine, values)})
        assert reported == expected
    finally:
        graph.close()
        procs.stop_all(children)


def test_lockstep_compensates_the_hand_weight_of_the_posture_the_check_chose():
    """The grasp controller node sets the F/T conditioner's centre of mass from the plan it
    adopts, the posture the whole-task check chose; lockstep must too. On the sliding door
    the check passes over the first posture (hook_precision) for a side push; a conditioner
    left with the first posture's centre of mass read a phantom wrench (17 -> 9 of 20
    successes under error)."""
    import numpy as np
    from physint_ros.core.pipeline import hand_center_of_mass
    from physint_ros.core.planner import plan_alternatives
    from physint_ros.sim.lockstep import _checker, Lockstep
    sc = load_scenario('sliding_door')
    plans = plan_alternatives(sc.models[0], sc.steps()[0])
    ls = Lockstep(plans[0], Episode(sc), feasibility=_checker(), alternatives=plans[1:])
    assert ls.plan.hand_posture != plans[0].hand_posture         # the case at hand
    np.testing.assert_allclose(ls.ft.com_sensor, hand_center_of_mass(ls.hand, ls.plan))
    assert not np.allclose(hand_center_of_mass(ls.hand, plans[0]), ls.ft.com_sensor)
