# Experiment 3 (paper Fig. 10 c-d): the cup stands in front of the robot at
# the table; the blue bottle is at the side table, hidden behind the pepper.
# Repair drives to the side table and sets the pepper aside.
behaviour: blue bottle grasp blue bottle
tables: [table, side table]
robot: {at: table}
objects:
  - {name: cup, category: container, on: table, position: [0.50, 0.00, 0.78]}
  - {name: milk carton, category: milk, on: table, position: [0.60, -0.25, 0.82]}
  - {name: cereal box, category: cereal, on: table, position: [0.65, 0.25, 0.85]}
  - {name: pepper, category: shaker, on: side table, position: [0.45, 0.05, 0.78]}
  - {name: wine sauce, category: sauce, on: side table, position: [0.60, -0.20, 0.80]}
  - {name: blue bottle, category: container, on: side table, position: [0.62, 0.08, 0.82]}
obstructions:
  - {blocker: pepper, target: blue bottle}
