"""`oos.sim`: the simulated worker arm (ground truth, fault injection) and the link simulator.

The arm node (`oos.sim.arm_node`, `oos sim`) stands in for the real arm driver on the wire
of msgs/README.md: it keeps the true world, re-checks every command with the rules of
docs/domain.md as its own oracle implements them (`oos.sim.oracle`, written apart from the
executive), executes it physics-free with simulated durations, and can be told to fail,
jam, drop the link or crash (`oos.sim.faults`). The link simulator (`oos.sim.link`,
`oos link`) is a TCP relay that cuts or fades the link outside contact windows, with
latency and rate per direction (docs/domain.md#replanning).
"""
