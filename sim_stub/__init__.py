"""`sim_stub`: the simulated worker arm (ground truth, fault injection) and the link simulator.

The arm node (`sim_stub.arm_node`, `oos sim`) stands in for the real arm driver on the wire
of DESIGN section 6: it keeps the true world, re-checks every command with the executive's own
operator rules, executes it physics-free with simulated durations, and can be told to fail,
jam, drop the link or crash (`sim_stub.faults`). The link simulator (`sim_stub.link`,
`oos link`) is a TCP relay that cuts the ground link outside contact windows (DESIGN section 7).
"""
