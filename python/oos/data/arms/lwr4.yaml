# KUKA LWR 4+ worker arm with the module interface adapter as its tool.
# Units: metres and degrees. Each segment is "rotate about `axis` (in the segment's own
# frame), then translate by `translation`"; the capsule of a segment runs along that
# translation with `radius` (a zero-length segment has no capsule).
# Dimensions: KUKA LWR 4+ data sheet (shoulder 0.3105 m, upper arm 0.40 m,
# forearm 0.39 m, flange 0.078 m); limits +-170/+-120 alternating.
name: kuka-lwr4plus
segments:
  - {name: a1, axis: [0, 0, 1], lower: -170, upper: 170, translation: [0, 0, 0.3105], radius: 0.070}
  - {name: a2, axis: [0, -1, 0], lower: -120, upper: 120, translation: [0, 0, 0.0], radius: 0.0}
  - {name: e1, axis: [0, 0, 1], lower: -170, upper: 170, translation: [0, 0, 0.40], radius: 0.065}
  - {name: a3, axis: [0, 1, 0], lower: -120, upper: 120, translation: [0, 0, 0.0], radius: 0.0}
  - {name: a4, axis: [0, 0, 1], lower: -170, upper: 170, translation: [0, 0, 0.39], radius: 0.060}
  - {name: a5, axis: [0, -1, 0], lower: -120, upper: 120, translation: [0, 0, 0.0], radius: 0.0}
  - {name: a6, axis: [0, 0, 1], lower: -170, upper: 170, translation: [0, 0, 0.078], radius: 0.050}
# The module interface adapter: a fixed segment from the flange to the gripper frame, whose
# z axis points out of the adapter (into the grasped module's face).
tool: {name: interface-adapter, translation: [0, 0, 0.12], radius: 0.050}
# The servicer body the arm is mounted on: an axis-aligned box in the arm's base frame.
servicer_body: {size: [0.50, 0.50, 0.40], center: [0, 0, -0.20]}
# The stowed arm (degrees, one per joint): folded over the servicer body, where it rides
# while the servicer moves (position_servicer stows it first); free of its own links and
# the body with nothing held.
stow: [0, 72.1, -144.2, -83.3, -9.3, 110.0, 0]
