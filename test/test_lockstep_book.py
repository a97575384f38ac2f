"""The book grasp in process (001 §6.3, 002 §V): the hand-written one-finger task tips the
book by more than 15 deg on the emulator's ground truth while holding the 10 N reference
on the pad."""
import numpy as np
import pinocchio as pin

from physint_ros.sim.lockstep import run_named_scenario


def test_book_tipped_with_the_force_reference_held():
    r = run_named_scenario('book_grasp')
    assert r['success'], (r['reason'], r['checks'])
    assert r['object_travel'] >= np.radians(15.0)
    # the pad pressed the book: the force along the task never went past the cap + 20 %
    assert r['peak_force_free_N'] <= 1.2 * r['force_cap_N']
    assert r['finger_states'] == {} and r['plan_rejected'] == ''


def test_a_finger_landed_on_the_neighbour_finds_the_free_edge_and_tips_the_book():
    """The model believes the shelf 15 mm along +x of O (toward green, the taller
    neighbour 2 mm from red): the finger lands across both tops, on green's. The edge
    search (limits.free_edge_x_m: red's left face, the row's end) slides it toward that
    face, down onto red, off its edge, and moves G back toward it; the red book tips (at
    467cb32, without the search, it did not move: 0.0 rad, measured)."""
    r = run_named_scenario('book_grasp', sensor_set='ft_tactile', record_every=50,
                           pose_errors={'bookshelf': pin.SE3(np.eye(3), np.array(
                               [0.015, 0.0, 0.0]))})
    assert r['success'], (r['reason'], r['checks'])
    assert r['object_travel'] >= np.radians(15.0)
    shift = r['grasp_shift_m']
    assert shift[0] < -0.010 and abs(shift[1]) < 1e-9 and abs(shift[2]) < 1e-9, shift
