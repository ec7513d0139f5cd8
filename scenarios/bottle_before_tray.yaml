name: Bottle before the tray
description: >
  A cereal box stands in the middle of a tray and a blue bottle in front of
  it (random layout experiment2 11, cut down).  Filled from the middle, the
  chocolate milk went to the tray's near corner, where the left arm's move
  down ran into the bottle, and repair set the bottle aside.  Now the tray
  fills from its far side, and a point the arm cannot reach down to is
  ruled out for another point of the tray: no repair, the bottle stays.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: tray, category: place, on: table, position: [0.565, 0.358, 0.73]}
    - {name: cereal box, category: cereal, on: tray, position: [0.565, 0.358, 0.85]}
    - {name: chocolate milk, category: milk, on: table, position: [0.599, -0.285, 0.82]}
    - {name: blue bottle, category: container, on: table, position: [0.46, 0.034, 0.82]}
timeline:
  - {at: 0.5, command: Put the chocolate milk on the tray}
expect:
  end:
    - on(chocolate milk, tray)
    - on(cereal box, tray)
    - on(blue bottle, table)
    - hands empty
    - nothing on the floor
  run:
    repaired: false
    order: [chocolate milk grasp chocolate milk, chocolate milk locate tray, chocolate milk release chocolate milk]
time_limit: 120
