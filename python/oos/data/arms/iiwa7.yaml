# KUKA LBR iiwa 7 R800 worker arm with the module interface adapter as its tool.
# Same conventions as lwr4.yaml. Dimensions: 0.340/0.400/0.400/0.126 m; j7 +-175 deg.
name: kuka-iiwa7-r800
segments:
  - {name: a1, axis: [0, 0, 1], lower: -170, upper: 170, translation: [0, 0, 0.340], radius: 0.075}
  - {name: a2, axis: [0, 1, 0], lower: -120, upper: 120, translation: [0, 0, 0.0], radius: 0.0}
  - {name: a3, axis: [0, 0, 1], lower: -170, upper: 170, translation: [0, 0, 0.400], radius: 0.070}
  - {name: a4, axis: [0, -1, 0], lower: -120, upper: 120, translation: [0, 0, 0.0], radius: 0.0}
  - {name: a5, axis: [0, 0, 1], lower: -170, upper: 170, translation: [0, 0, 0.400], radius: 0.065}
  - {name: a6, axis: [0, 1, 0], lower: -120, upper: 120, translation: [0, 0, 0.0], radius: 0.0}
  - {name: a7, axis: [0, 0, 1], lower: -175, upper: 175, translation: [0, 0, 0.126], radius: 0.050}
tool: {name: interface-adapter, translation: [0, 0, 0.12], radius: 0.050}
servicer_body: {size: [0.50, 0.50, 0.40], center: [0, 0, -0.20]}
# The stowed arm (degrees, one per joint): folded over the servicer body, where it rides
# while the servicer moves (position_servicer stows it first); free of its own links and
# the body with nothing held.
stow: [0, 72.1, -144.2, -83.3, -9.3, 110.0, 0]
