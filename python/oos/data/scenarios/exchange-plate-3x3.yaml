# oos scenario exchange-plate-3x3
name: exchange-plate-3x3
edge: 0.4
arm: lwr4
modules:
  - {id: M0, cell: [0, 0, 0], orientation: [0, 0, 0]}
  - {id: M1, cell: [1, 0, 0], orientation: [0, 0, 0]}
  - {id: M2, cell: [2, 0, 0], orientation: [0, 0, 0], payload: {-z: camera}}
  - {id: M3, cell: [0, 1, 0], orientation: [0, 0, 0]}
  - {id: M4, cell: [1, 1, 0], orientation: [0, 0, 0]}
  - {id: M5, cell: [2, 1, 0], orientation: [0, 0, 0]}
  - {id: M6, cell: [0, 2, 0], orientation: [0, 0, 0]}
  - {id: M7, cell: [1, 2, 0], orientation: [0, 0, 0]}
  - {id: M8, cell: [2, 2, 0], orientation: [0, 0, 0], payload: {"+z": antenna}}
  - {id: S1, cell: [3, 1, 0], orientation: [0, 0, 0]}
locks: all
anchor: M0
servicer: {cell: [1, 1, 2], offset: [0, 0, 0], orientation: 0}
goal:
  - {module: M4, cell: [1, -1, 0], orientation: [0, 0, 0]}
  - {module: S1, cell: [1, 1, 0], orientation: [0, 0, 0]}
