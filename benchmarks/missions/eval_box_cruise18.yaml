name: eval_box_cruise18
description: Fast cruise at 18 m/s airspeed (setpoint and start) on a clockwise rounded rectangle 400 m x 300 m with 80 m corners, 3 m/s wind from 200 deg. Start 30 m before the west leg, 20 m outside it.
duration_s: 150
initial: {north_m: -150, east_m: -170, alt_m: 100, airspeed_mps: 18, heading_deg: 0}
setpoints: {airspeed_mps: 18, alt_m: 100}
wind:
  steady: {speed_mps: 3, from_deg: 200}
mission:
  type: box
  center_m: [0, 0]
  size_m: [400, 300]
  turn_radius_m: 80
  direction: cw
metrics: {settle_s: 30}
