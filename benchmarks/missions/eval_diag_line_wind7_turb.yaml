name: eval_diag_line_wind7_turb
description: Diagonal line toward 45 deg, 7 m/s wind from 100 deg (mostly across the line) with light Dryden turbulence, start 30 m left of the path.
duration_s: 100
initial: {north_m: 21, east_m: -21, alt_m: 100, airspeed_mps: 14, heading_deg: 45}
setpoints: {airspeed_mps: 14, alt_m: 100}
wind:
  steady: {speed_mps: 7, from_deg: 100}
  turbulence: {model: dryden, severity: light}
mission:
  type: line
  start_m: [0, 0]
  end_m: [1100, 1100]
metrics: {settle_s: 30}
