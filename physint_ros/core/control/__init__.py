"""Control laws of the physical interaction (001 §4.3): F/T conditioning, twist limits,
the grasp controller (eq. 4) and the task controller (eq. 5-7)."""
from physint_ros.core.control.ft import FTConditioner
from physint_ros.core.control.grasp_controller import GraspController, GraspInputs, \
    GraspOutputs
from physint_ros.core.control.limits import TwistLimiter, TwistLimits
from physint_ros.core.control.task_controller import TaskController, TaskInputs, TaskOutputs

__all__ = ['FTConditioner', 'GraspController', 'GraspInputs', 'GraspOutputs', 'TaskController',
           'TaskInputs', 'TaskOutputs', 'TwistLimiter', 'TwistLimits']
