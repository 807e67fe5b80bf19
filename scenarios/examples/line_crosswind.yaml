name: line_crosswind
description: Straight line north in an 8 m/s crosswind from the east, starting 30 m right of the path.
duration_s: 80
initial: {north_m: 0, east_m: 30, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
setpoints: {airspeed_mps: 14, alt_m: 100}
wind:
  steady: {speed_mps: 8, from_deg: 90}
mission:
  type: line
  start_m: [0, 0]
  end_m: [1300, 0]
guidance: {controller: l1}
metrics: {settle_s: 30}
