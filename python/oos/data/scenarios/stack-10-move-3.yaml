# oos scenario stack-10-move-3
name: stack-10-move-3
edge: 0.4
arm: lwr4
modules:
  - {id: M0, cell: [0, 0, 0], orientation: [0, 0, 0]}
  - {id: M1, cell: [1, 0, 0], orientation: [0, 0, 0]}
  - {id: M2, cell: [2, 0, 0], orientation: [0, 0, 0]}
  - {id: M3, cell: [3, 0, 0], orientation: [0, 0, 0]}
  - {id: M4, cell: [4, 0, 0], orientation: [0, 0, 0]}
  - {id: M5, cell: [5, 0, 0], orientation: [0, 0, 0]}
  - {id: M6, cell: [6, 0, 0], orientation: [0, 0, 0]}
  - {id: M7, cell: [7, 0, 0], orientation: [0, 0, 0]}
  - {id: M8, cell: [8, 0, 0], orientation: [0, 0, 0]}
  - {id: M9, cell: [9, 0, 0], orientation: [0, 0, 0]}
locks: all
anchor: M0
servicer: {cell: [0, -2, 0], offset: [0, 0, 0], orientation: 0}
goal:
  - {module: M9, cell: [-1, 0, 0], orientation: [0, 0, 0]}
  - {module: M8, cell: [-2, 0, 0], orientation: [0, 0, 0]}
  - {module: M7, cell: [-3, 0, 0], orientation: [0, 0, 0]}
