"""The onboard executive (docs/executive.md): the state machine's tables (`machine`), the
deterministic core that runs them (`core`, with `core_state`, `arm_actions`, `goal_actions`
and the persisted `progress`), the one function that feeds it inputs (`inputs`), one decision
with its persistence (`decider`, `store`), buffered telemetry (`telemetry`), the bounded
inbox (`inbox`) and the Zenoh node (`executive_node`)."""
