name: Bottle before the tray
description: >
  A cereal box stands in the middle of a tray, so the chocolate milk goes
  down at the tray's right-hand edge; the left arm's straight move down
  there runs into a blue bottle in front of the tray (random layout
  experiment2 11, cut down; the bottle 3-4 cm nearer the tray since the
  tray fills from its far side).  No base pose helps.  The check names the
  bottle, repair sets it aside on the table with the free right hand (not
  on the tray it blocked), and the milk, still in the left hand, is set on
  the tray.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: tray, category: place, on: table, position: [0.565, 0.358, 0.73]}
    - {name: cereal box, category: cereal, on: tray, position: [0.565, 0.358, 0.85]}
    - {name: chocolate milk, category: milk, on: table, position: [0.599, -0.285, 0.82]}
    - {name: blue bottle, category: container, on: table, position: [0.49, 0.07, 0.82]}
timeline:
  - {at: 0.5, command: Put the chocolate milk on the tray}
expect:
  end:
    - on(chocolate milk, tray)
    - on(cereal box, tray)
    - hands empty
    - nothing on the floor
  run:
    repaired: true
    order: [chocolate milk grasp chocolate milk, blue bottle grasp blue bottle, blue bottle locate table,
            blue bottle release blue bottle, chocolate milk locate tray]
time_limit: 120
