name: A toy box at the far side
description: >
  The toy box stands 0.92 m ahead of the stand pose, beyond both arms'
  reach from there (about 0.45-0.62 m). No hand can throw into it from
  where the base stands, so the geometric check tries base poses along and
  toward the table: each throw goes after a base move that brings the box
  within reach of the hand holding the toy.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: red triangle toy, category: toy, on: table, position: [0.5, -0.25, 0.75]}
    - {name: red arc toy, category: toy, on: table, position: [0.5, 0.2, 0.75]}
    - {name: toy box a, category: toy box, on: table, position: [0.92, 0.0, 0.75]}
timeline:
  - {at: 0.5, command: put the toys in the box}
expect:
  end:
    - in(red triangle toy, toy box a)
    - in(red arc toy, toy box a)
    - hands empty
    - nothing on the floor
  run:
    base_moved: true
time_limit: 120
