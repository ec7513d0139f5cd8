# The milk carton stands behind the toaster, which no hand can lift: there
# is no repair, and the planner must say so instead of failing.
behaviour: milk carton grasp milk carton
tables: [table]
robot: {at: table}
objects:
  - {name: toaster, category: toaster, on: table, position: [0.45, -0.10, 0.80]}
  - {name: milk carton, category: milk, on: table, position: [0.65, -0.12, 0.82]}
  - {name: bread, category: bread, on: table, position: [0.50, 0.20, 0.76]}
obstructions:
  - {blocker: toaster, target: milk carton}
