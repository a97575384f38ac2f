"""physint-snapshot SCENE out.png — render an emulator scene offscreen (or view it).

SCENE is a scenario (a name in config/scenarios/ or a scenario file) or an object model
(a name in config/objects/ or a model file). The image is rendered with MuJoCo offscreen
through EGL or OSMesa (Debian: `apt-get install -y libegl1` or `libosmesa6`); the backend
is MUJOCO_GL when set, else the first of egl, osmesa that the system provides. `--viewer`
opens MuJoCo's passive viewer instead (needs a display) and runs the physics, holding the
arm, until the window is closed.

`--plan PLAN.json` (a PhysicalInteractionTask as `physint-plan` prints it) or `--show-plan`
(the scenario's first step, planned here) draws the plan into the image: triads of its
grasp, task, hand and pre-grasp frames and the task direction (physint_ros.viz.markers),
placed with the scene's pose of the plan's object, as decorative MuJoCo geoms.

Exit status: 0 done, 1 bad scene, 2 bad arguments, 3 no usable GL backend or display.
"""
from __future__ import annotations

import argparse
import ctypes.util
import os
from pathlib import Path
import sys
import time

BACKENDS = ('egl', 'osmesa')
_LIBS = {'egl': ('EGL',), 'osmesa': ('OSMesa',), 'glfw': ('glfw', 'GL')}


def pick_backend(env: dict | None = None) -> str | None:
    """MUJOCO_GL when set, else the first offscreen backend whose library is installed."""
    env = os.environ if env is None else env
    chosen = env.get('MUJOCO_GL')
    if chosen:
        return chosen
    for backend in BACKENDS:
        if all(ctypes.util.find_library(lib) for lib in _LIBS[backend]):
            return backend
    return None


def _floats(text: str, n: int, what: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(',')]
    except ValueError:
        values = []
    if len(values) != n:
        raise argparse.ArgumentTypeError(f'{what}: expected {n} comma-separated numbers, '
                                         f'got {text!r}')
    return values


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='physint-snapshot', description=__doc__.split('\n')[0])
    p.add_argument('scene', help='scenario or object model (name or path)')
    p.add_argument('out', nargs='?', help='output PNG (not needed with --viewer)')
    p.add_argument('--width', type=int, default=960, help='image width (px, <= 1280)')
    p.add_argument('--height', type=int, default=720, help='image height (px, <= 960)')
    p.add_argument('--camera', type=lambda t: _floats(t, 3, '--camera'), default=None,
                   metavar='AZ,EL,DIST', help='azimuth, elevation (deg), distance (m)')
    p.add_argument('--lookat', type=lambda t: _floats(t, 3, '--lookat'), default=None,
                   metavar='X,Y,Z', help='camera target in world (m)')
    p.add_argument('--posture', default='', help='hand posture of the hand config')
    p.add_argument('--viewer', action='store_true', help="open MuJoCo's passive viewer")
    plan = p.add_mutually_exclusive_group()
    plan.add_argument('--plan', metavar='PLAN.json', help='draw this plan\'s frames and '
                      'pre-grasp (a PhysicalInteractionTask JSON, e.g. physint-plan output)')
    plan.add_argument('--show-plan', action='store_true', help='plan the scenario\'s first '
                      'step and draw its frames and pre-grasp')
    return p


def load_plan_markers(args, setup) -> list:
    """The plan's marker records (viz.markers.plan_markers) in the scene's world, or []
    without --plan / --show-plan; ValueError / OSError with a message when the plan cannot
    be read or made, or its object is not in the scene."""
    if not (args.plan or args.show_plan):
        return []
    from physint_msgs_py.records import PhysicalInteractionTask
    from physint_ros.viz.markers import plan_markers
    if args.plan:
        plan = PhysicalInteractionTask.from_json(Path(args.plan).read_text())
    else:
        from physint_ros.core.planner import plan as make_plan
        from physint_ros.core.scenario import load_scenario
        try:
            scenario = load_scenario(args.scene)
        except (FileNotFoundError, ValueError):
            raise ValueError(f'--show-plan needs a scenario, got {args.scene!r} (give a plan '
                             f'with --plan)') from None
        step = scenario.steps()[0]
        if isinstance(step, PhysicalInteractionTask):
            plan = step
        else:
            plan = make_plan(scenario.object(step.object).model, step)
    models = {m.name: m for m in setup.objects}
    if plan.object not in models:
        raise ValueError(f'the plan is for object {plan.object!r}, not in the scene '
                         f'(objects: {", ".join(models) or "none"})')
    return plan_markers(plan, models[plan.object].world_M_object())


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:
        return int(exit_.code or 0)
    if not args.viewer and not args.out:
        print('physint-snapshot: give an output PNG path (or --viewer)', file=sys.stderr)
        return 2
    if not (16 <= args.width <= 1280 and 16 <= args.height <= 960):
        print(f'physint-snapshot: image size must be within 16..1280 x 16..960 px, got '
              f'{args.width} x {args.height}', file=sys.stderr)
        return 2
    if args.viewer:
        if not (os.environ.get('DISPLAY') or os.environ.get('WAYLAND_DISPLAY')):
            print('physint-snapshot: --viewer needs a display (DISPLAY is not set); render '
                  'to a PNG instead', file=sys.stderr)
            return 3
        os.environ.setdefault('MUJOCO_GL', 'glfw')
    else:
        backend = pick_backend()
        if backend is None:
            print('physint-snapshot: no offscreen GL backend found: install EGL or OSMesa '
                  '(apt-get install -y libegl1, or libosmesa6) or set MUJOCO_GL',
                  file=sys.stderr)
            return 3
        os.environ['MUJOCO_GL'] = backend

    chosen = os.environ['MUJOCO_GL']
    missing = [lib for lib in _LIBS.get(chosen, ()) if not ctypes.util.find_library(lib)]
    if missing:
        print(f'physint-snapshot: MUJOCO_GL={chosen} but lib{missing[0]} is not installed '
              '(apt-get install -y libegl1, or libosmesa6; or MUJOCO_GL=egl)', file=sys.stderr)
        return 3
    # MuJoCo reads MUJOCO_GL when it is imported: import the simulator only now.
    try:
        import mujoco
    except Exception as err:  # noqa: BLE001 - PyOpenGL fails in several ways without GL
        print(f'physint-snapshot: MuJoCo cannot load the {chosen} GL backend '
              f'({type(err).__name__}: {err})', file=sys.stderr)
        return 3
    from physint_ros.core.object_model import ObjectModelError
    from physint_ros.sim.scenario_scene import resolve_scene
    from physint_ros.sim.scene import build_scene, SceneError

    try:
        setup = resolve_scene(args.scene)
        scene = build_scene(setup.objects, world_M_base=setup.world_M_base,
                            q_arm0=setup.q_arm0)
        if args.posture:
            scene = build_scene(setup.objects, world_M_base=setup.world_M_base,
                                q_arm0=setup.q_arm0, hand=scene.hand,
                                hand0=scene.hand.posture_targets(args.posture))
    except (FileNotFoundError, ObjectModelError, SceneError, ValueError) as err:
        print(f'physint-snapshot: {err}', file=sys.stderr)
        return 1
    try:
        overlay = load_plan_markers(args, setup)
    except (OSError, ValueError) as err:    # RecordError, PlanningError are ValueErrors
        print(f'physint-snapshot: plan: {" ".join(str(err).split())}', file=sys.stderr)
        return 1
    data = scene.new_data()
    camera = _camera(mujoco, scene, data, args)
    if args.viewer:
        return _view(mujoco, scene, camera)
    try:
        renderer = mujoco.Renderer(scene.model, height=args.height, width=args.width)
    except Exception as err:  # noqa: BLE001 - GL errors come in several types
        print(f'physint-snapshot: cannot open an offscreen GL context with MUJOCO_GL='
              f'{os.environ["MUJOCO_GL"]} ({type(err).__name__}: {err}); install EGL or '
              'OSMesa (apt-get install -y libegl1, or libosmesa6)', file=sys.stderr)
        return 3
    from physint_ros.sim.overlay import add_marker_geoms
    try:
        renderer.update_scene(data, camera)
        added = add_marker_geoms(mujoco, renderer.scene, overlay)
        pixels = renderer.render()
    finally:
        renderer.close()
    from PIL import Image
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(pixels).save(out)
    print(f'{out}: {args.width}x{args.height} px, {len(setup.objects)} object(s) from '
          f'{setup.source}, MUJOCO_GL={os.environ["MUJOCO_GL"]}'
          + (f', {added} plan geoms' if overlay else ''))
    return 0


def _camera(mujoco, scene, data, args):
    import numpy as np
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    points = [scene.world_M_base.translation + np.array([0.0, 0.0, 0.5])]
    for obj in scene.objects:
        points.append(obj.world_M_object().translation)
    lookat = np.mean(points, axis=0) if args.lookat is None else np.asarray(args.lookat)
    spread = max(float(np.max(np.ptp(np.array(points), axis=0))), 0.8)
    az, el, dist = args.camera if args.camera is not None else (30.0, -20.0, 1.2 + spread)
    cam.lookat[:] = lookat
    cam.azimuth, cam.elevation, cam.distance = az, el, dist
    return cam


def _view(mujoco, scene, camera) -> int:
    import mujoco.viewer
    from physint_ros.sim.emulator import Emulator
    emu = Emulator(scene)
    try:
        with mujoco.viewer.launch_passive(emu.model, emu.data) as viewer:
            viewer.cam.lookat[:] = camera.lookat
            viewer.cam.azimuth, viewer.cam.elevation = camera.azimuth, camera.elevation
            viewer.cam.distance = camera.distance
            while viewer.is_running():
                start = time.perf_counter()
                with viewer.lock():
                    emu.step()
                viewer.sync()
                time.sleep(max(0.0, emu.control_period - (time.perf_counter() - start)))
    except Exception as err:  # noqa: BLE001 - no display / GLFW errors
        print(f'physint-snapshot: cannot open the viewer ({type(err).__name__}: {err})',
              file=sys.stderr)
        return 3
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
