"""Everything that decides a command: the inner-loop autopilot and the guidance laws."""
