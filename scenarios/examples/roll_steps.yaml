name: roll_steps
description: Scripted bank-reference steps and a 2-1-1 manoeuvre, no mission (exercises the inner loop).
duration_s: 40
initial: {north_m: 0, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
guidance:
  controller: scripted
  scripted:
    steps: [{at_s: 5, bank_deg: 30}, {at_s: 15, bank_deg: -20}, {at_s: 25, bank_deg: 0}]
    maneuvers: [{type: 2-1-1, start_s: 30, amplitude_deg: 15, unit_s: 1.0}]
