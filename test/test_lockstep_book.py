"""The book grasp in process (001 §6.3, 002 §V): the hand-written one-finger task tips the
book by more than 15 deg on the emulator's ground truth while holding the 10 N reference
on the pad."""
import numpy as np

from physint_ros.sim.lockstep import run_named_scenario


def test_book_tipped_with_the_force_reference_held():
    r = run_named_scenario('book_grasp')
    assert r['success'], (r['reason'], r['checks'])
    assert r['object_travel'] >= np.radians(15.0)
    # the pad pressed the book: the force along the task never went past the cap + 20 %
    assert r['peak_force_free_N'] <= 1.2 * r['force_cap_N']
    assert r['finger_states'] == {} and r['plan_rejected'] == ''
