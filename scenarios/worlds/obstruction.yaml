# Experiment 2 (paper Fig. 10 a): the pepper stands in front of the milk
# carton, so "milk carton grasp milk carton" cannot run; repair sets the
# pepper aside on a free spot of the table first.
behaviour: milk carton grasp milk carton
tables: [table]
robot: {at: table}
objects:
  - {name: tray, category: place, on: table, position: [0.55, 0.4, 0.75]}
  - {name: blue bottle, category: container, on: table, position: [0.62, 0.08, 0.80]}
  - {name: pepper, category: shaker, on: table, position: [0.45, -0.12, 0.78]}
  - {name: milk carton, category: milk, on: table, position: [0.62, -0.14, 0.82]}
  - {name: bowl, category: bowl, on: table, position: [0.50, 0.10, 0.76]}
  - {name: cereal box, category: cereal, on: table, position: [0.65, -0.30, 0.85]}
obstructions:
  - {blocker: pepper, target: milk carton}
