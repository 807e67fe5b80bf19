"""The Pixhawk stand-in: attitude/rate loops, TECS and turn coordination at 120 Hz."""

from controllers.autopilot.autopilot import Autopilot, AutopilotCommand
from controllers.autopilot.gains import AutopilotGains, load_gains

__all__ = ["Autopilot", "AutopilotCommand", "AutopilotGains", "load_gains"]
