name: Experiment 1 (paper Fig. 9)
description: >
  "Arrange toys" on a table that also holds a breakfast.  While the robot
  sorts the toys into their boxes, the user steps in and makes a cereal
  (grasp the cereal box, pour it into the bowl, put it back).  The robot
  pauses and watches; once the user is still it infers the intention, does
  the milk part for them, then finishes the toys.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: red arc toy, category: toy, on: table, position: [0.45, -0.46, 0.75]}
    - {name: green square toy, category: toy, on: table, position: [0.45, -0.3, 0.75]}
    - {name: blue cylinder toy, category: toy, on: table, position: [0.45, -0.14, 0.75]}
    - {name: toy box a, category: toy box, on: table, position: [0.63, -0.48, 0.75]}
    - {name: toy box b, category: toy box, on: table, position: [0.64, -0.27, 0.75]}
    - {name: toy box c, category: toy box, on: table, position: [0.63, -0.06, 0.75]}
    - {name: bowl, category: bowl, on: table, position: [0.45, 0.18, 0.76]}
    - {name: cereal box, category: cereal, on: table, position: [0.6, 0.3, 0.85]}
    - {name: milk carton, category: milk, on: table, position: [0.47, 0.44, 0.82]}
timeline:
  - {at: 0.5, command: Arrange toys}
  - at: 6.0
    user: [cereal box grasp cereal box, cereal box move bowl, cereal box pour bowl,
           cereal box locate cereal box, cereal box release cereal box]
expect:
  end:
    - in(red arc toy, toy box a)
    - in(green square toy, toy box b)
    - in(blue cylinder toy, toy box c)
    - contains(bowl, cereal box)
    - contains(bowl, milk carton)
    - hands empty
    - nothing on the floor
  run:
    paused: true
    order:
      - milk carton grasp milk carton
      - milk carton pour bowl
      - milk carton release milk carton
      - blue cylinder toy throw toy box c
    user: [cereal box grasp cereal box, cereal box move bowl, cereal box pour bowl,
           cereal box locate cereal box, cereal box release cereal box]
time_limit: 200
