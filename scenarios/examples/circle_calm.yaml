name: circle_calm
description: Clockwise circle of radius 60 m in still air, starting 100 m north of the centre heading north.
duration_s: 60
initial: {north_m: 100, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
mission:
  type: circle
  center_m: [0, 0]
  radius_m: 60
  direction: cw
guidance: {controller: l1}
metrics: {settle_s: 20}
