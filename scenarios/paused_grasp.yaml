name: Grasp paused with the fingers closed
description: >
  The user starts making cereal just as the left hand's fingers close on
  a toy, before the toy is held (random layout experiment1 30, cut down).
  The robot pauses and watches, infers the milk part, and does it first,
  with the left hand: that arm goes back to rest first, and opens its
  fingers before it does, so the toy stays where it stands.  Drawn back
  with its fingers shut, the arm dragged the toy into the milk carton and
  the carton off the table.  Then the toy goes into its box.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: milk, category: milk, on: table, position: [0.454, 0.412, 0.82]}
    - {name: frosted flakes cereal, category: cereal, on: table, position: [0.56, -0.095, 0.83]}
    - {name: pink bowl, category: bowl, on: table, position: [0.456, 0.17, 0.755]}
    - {name: red square toy, category: toy, on: table, position: [0.531, 0.018, 0.745]}
    - {name: toy box a, category: toy box, on: table, position: [0.639, -0.443, 0.78]}
timeline:
  - {at: 0.5, command: sort those toys out}
  - at: 4.0
    user:
      - frosted flakes cereal grasp frosted flakes cereal
      - frosted flakes cereal move pink bowl
      - frosted flakes cereal pour pink bowl
      - frosted flakes cereal locate frosted flakes cereal
      - frosted flakes cereal release frosted flakes cereal
expect:
  end:
    - in(red square toy, toy box a)
    - contains(pink bowl, frosted flakes cereal)
    - contains(pink bowl, milk)
    - hands empty
    - nothing on the floor
  run:
    paused: true
    order: [milk grasp milk, milk release milk, red square toy grasp red square toy, red square toy throw toy box a]
time_limit: 120
