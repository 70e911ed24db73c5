# oos scenario stack-20-move-9
name: stack-20-move-9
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
  - {id: M10, cell: [10, 0, 0], orientation: [0, 0, 0]}
  - {id: M11, cell: [11, 0, 0], orientation: [0, 0, 0]}
  - {id: M12, cell: [12, 0, 0], orientation: [0, 0, 0]}
  - {id: M13, cell: [13, 0, 0], orientation: [0, 0, 0]}
  - {id: M14, cell: [14, 0, 0], orientation: [0, 0, 0]}
  - {id: M15, cell: [15, 0, 0], orientation: [0, 0, 0]}
  - {id: M16, cell: [16, 0, 0], orientation: [0, 0, 0]}
  - {id: M17, cell: [17, 0, 0], orientation: [0, 0, 0]}
  - {id: M18, cell: [18, 0, 0], orientation: [0, 0, 0]}
  - {id: M19, cell: [19, 0, 0], orientation: [0, 0, 0]}
locks: all
anchor: M0
servicer: {cell: [0, -2, 0], offset: [0, 0, 0], orientation: 0}
goal:
  - {module: M19, cell: [-1, 0, 0], orientation: [0, 0, 0]}
  - {module: M18, cell: [-2, 0, 0], orientation: [0, 0, 0]}
  - {module: M17, cell: [-3, 0, 0], orientation: [0, 0, 0]}
  - {module: M16, cell: [-4, 0, 0], orientation: [0, 0, 0]}
  - {module: M15, cell: [-5, 0, 0], orientation: [0, 0, 0]}
  - {module: M14, cell: [-6, 0, 0], orientation: [0, 0, 0]}
  - {module: M13, cell: [-7, 0, 0], orientation: [0, 0, 0]}
  - {module: M12, cell: [-8, 0, 0], orientation: [0, 0, 0]}
  - {module: M11, cell: [-9, 0, 0], orientation: [0, 0, 0]}
