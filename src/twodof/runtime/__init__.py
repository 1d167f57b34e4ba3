"""The run-time control loop of appendix C: a fixed-rate loop over a hardware
interface, one digital controller per joint, live switching, logging."""

from .hardware import HardwareInterface, JointState, SimulatedRobot
from .loop import ControlLoop, LoopReport

__all__ = ["HardwareInterface", "JointState", "SimulatedRobot", "ControlLoop", "LoopReport"]
