name: eval_box_ccw_wind5
description: Counter-clockwise rounded rectangle 300 m x 200 m, 60 m corners, 5 m/s wind from 30 deg; starts 30 m south of the east leg's start and 20 m east of it, heading north.
duration_s: 150
initial: {north_m: -120, east_m: 120, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
wind:
  steady: {speed_mps: 5, from_deg: 30}
mission:
  type: box
  center_m: [0, 0]
  size_m: [300, 200]
  turn_radius_m: 60
  direction: ccw
metrics: {settle_s: 30}
