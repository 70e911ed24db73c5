"""The onboard executive: the deterministic core (`core`), its Zenoh node (`executive_node`),
persistence (`store`) and buffered telemetry (`telemetry`)."""
