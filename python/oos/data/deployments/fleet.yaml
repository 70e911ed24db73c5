# The fleet of `make demo-fleet`: two servicers, each with its executive and arm on its own
# onboard computer, and one ground segment whose router reaches each onboard router through
# a link simulator (the space link, with contact windows). `oos deploy check` validates it
# and draws it; `oos deploy up` runs it on this machine, `oos deploy netns` (root) in one
# network namespace per host.
deployment: fleet
lease_ms: 3000
hosts:
  ground:
    - {kind: router, name: ground, port: 7447, connect: [space1, space2]}
    - kind: link
      name: space1
      port: 7461
      target: servicer1
      latency: 0.05
      schedule: {blackouts: [{start: 7, duration: 5}]}
    - kind: link
      name: space2
      port: 7462
      target: servicer2
      latency: 0.05
      schedule: {blackouts: [{start: 7, duration: 5}]}
    - {kind: recorder, name: recorder, servicers: all, file: fleet.mcap}
  servicer1-obc:
    - {kind: router, name: servicer1, port: 7451, servicers: [servicer1]}
    - {kind: executive, servicer: servicer1, scenario: ../scenarios/exchange-plate-3x3.yaml}
    - {kind: arm, servicer: servicer1, scenario: ../scenarios/exchange-plate-3x3.yaml, speed: 4}
  servicer2-obc:
    - {kind: router, name: servicer2, port: 7452, servicers: [servicer2]}
    - {kind: executive, servicer: servicer2, scenario: ../scenarios/exchange-plate-3x3.yaml}
    - {kind: arm, servicer: servicer2, scenario: ../scenarios/exchange-plate-3x3.yaml, speed: 4}
