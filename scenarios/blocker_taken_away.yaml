name: Blocker taken away
description: >
  The mayonnaise stands in front of the barbecue sauce, so repair sets it
  aside first; someone takes it away as the hand reaches for it (written
  by an outside tester).  The steps that would set it aside are moot: they
  are dropped, the sauce's grasp is checked again, and the sauce is
  poured.  The robot had looked for the mayonnaise, then stopped.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: barbecue sauce, category: sauce, on: table, position: [0.60, 0.22, 0.83]}
    - {name: mayonnaise, category: squeezer, on: table, position: [0.47, 0.22, 0.83]}
    - {name: pepper, category: shaker, on: table, position: [0.60, 0.29, 0.80]}
    - {name: salt, category: shaker, on: table, position: [0.60, 0.15, 0.80]}
    - {name: pink cup, category: container, on: table, position: [0.50, -0.25, 0.80]}
    - {name: grape juice, category: drink, on: table, position: [0.60, -0.10, 0.85]}
timeline:
  - {at: 0.5, command: I want some barbecue sauce}
  - after: {started: mayonnaise grasp mayonnaise}
    delay: 0.4
    disturbance: {remove: mayonnaise}
expect:
  end:
    - contains(pink cup, barbecue sauce)
    - not contains(pink cup, grape juice)
    - hands empty
    - nothing on the floor
  run:
    repaired: true
    absent: [mayonnaise release mayonnaise]
    order: [barbecue sauce grasp barbecue sauce, barbecue sauce pour pink cup, barbecue sauce release barbecue sauce]
time_limit: 120
