"""The run-time control loop of appendix C: a fixed-rate loop over a hardware
interface, one digital controller per joint, live switching, logging, a safety
policy and the real-time set-up of its thread."""

from .hardware import HardwareInterface, JointState, SimulatedRobot
from .loop import ControlLoop, LoopReport
from .safety import Fault, SafetyPolicy

__all__ = ["HardwareInterface", "JointState", "SimulatedRobot", "ControlLoop", "LoopReport",
           "SafetyPolicy", "Fault"]
