name: eval_line_crosswind_step5_turb
description: Line north in light Dryden turbulence; a 5 m/s crosswind from the east sets in at once at 50 s (from still air). Start 30 m right of the path.
duration_s: 100
initial: {north_m: 0, east_m: 30, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
wind:
  turbulence: {model: dryden, severity: light}
  schedule:
    - {at_s: 50, steady: {speed_mps: 5, from_deg: 90}}
mission:
  type: line
  start_m: [0, 0]
  end_m: [1500, 0]
metrics: {settle_s: 30}
