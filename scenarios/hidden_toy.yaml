name: A toy hidden behind a cereal box
description: >
  The blue toy stands 13 cm behind a cereal box, out of the head camera's
  sight from where the robot stands when it is told to arrange the toys
  (random layout experiment1 40 of bench/layouts.py, without the user).
  The memory's plan sorts the one toy it was told of.  When the base moves
  along the table for the throw, the blue toy comes into view: the
  command is asked again with it, and the robot sorts it too; the red toy,
  already in its box, is not taken out again.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: red square toy, category: toy, on: table, position: [0.534, -0.085, 0.745]}
    - {name: toy box a, category: toy box, on: table, position: [0.652, 0.281, 0.78]}
    - {name: frosted flakes cereal, category: cereal, on: table, position: [0.456, 0.067, 0.83]}
    - {name: bowl, category: bowl, on: table, position: [0.553, -0.221, 0.755]}
    - {name: blue triangle toy, category: toy, on: table, position: [0.591, 0.072, 0.745]}
    - {name: toy box c, category: toy box, on: table, position: [0.613, -0.424, 0.78]}
timeline:
  - {at: 0.5, command: Arrange toys}
expect:
  end:
    - in(red square toy, toy box a)
    - in(blue triangle toy, toy box c)
    - hands empty
    - nothing on the floor
  run:
    order: [red square toy throw toy box a, blue triangle toy grasp blue triangle toy]
time_limit: 90
