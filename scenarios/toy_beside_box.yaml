name: Toy beside its box
description: >
  A toy stands 6 cm beside a toy box, with a drink 11 cm in front of it
  (random layout toys 29 of bench/layouts.py, cut down).  The hand from
  above is 20 cm across its fingers: the usual top grasp runs its palm into
  the box, which no repair can move, and the grasp turned a quarter runs it
  into the juice.  The check reports the juice, the blocker a repair can
  set aside, so repair moves the juice and the turned grasp takes the toy.
world:
  tables: [dining table]
  robot: {at: dining table}
  objects:
    - {name: toy box a, category: toy box, on: dining table, position: [0.618, -0.175, 0.78]}
    - {name: toy box b, category: toy box, on: dining table, position: [0.637, 0.183, 0.78]}
    - {name: green square toy, category: toy, on: dining table, position: [0.578, -0.349, 0.745]}
    - {name: grape juice, category: drink, on: dining table, position: [0.468, -0.359, 0.82]}
timeline:
  - {at: 0.5, command: sort those toys out}
expect:
  end:
    - in(green square toy, toy box b)
    - hands empty
    - nothing on the floor
  run:
    repaired: true
    order: [grape juice grasp grape juice, grape juice release grape juice, green square toy grasp green square toy]
time_limit: 90
