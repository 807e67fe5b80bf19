# Flight envelope of the JSBSim Techpod, checked when a scenario is loaded
# (harness/envelope.py): a scenario asking for less or more is bad input (exit 2).
# stall: the lowest airspeed JSBSim trims level flight at (9.25 m/s fails, 9.3 m/s trims
# with alpha 13.5 deg at the CL break; README: the stall test reaches the break at 9.3 m/s).
stall_airspeed_mps: 9.3
# max: the highest level-flight trim airspeed (22 m/s trims at throttle 0.92, 23 m/s has
# not enough thrust).
max_airspeed_mps: 22.0
