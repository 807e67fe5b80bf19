name: eval_circle_r120_calm
description: Clockwise loiter R = 120 m in still air. Start 30 m outside heading east (the tangent there).
duration_s: 120
initial: {north_m: 150, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 90}
mission:
  type: circle
  center_m: [0, 0]
  radius_m: 120
  direction: cw
metrics: {settle_s: 30}
