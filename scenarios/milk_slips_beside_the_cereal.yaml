name: The milk slips beside the cereal
description: >
  Experiment 1, with the milk carton slipping from the hand on its way to
  the bowl (a case of bench/disturb.py). It lands beside the cereal box,
  which blocks every grasp of it: the repair sets the box aside. It was set
  down where it had blocked the grasp, three times, and the robot gave up
  with the toys unsorted. Where an object blocked an arm's way is now ruled
  out for its set-aside while the other stays there.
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
  - after: {started: milk carton move bowl}
    delay: 0.4098
    disturbance: {drop: milk carton}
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
    repaired: true
    order:
      - milk carton pour bowl
      - milk carton release milk carton
      - blue cylinder toy throw toy box c
    user: [cereal box grasp cereal box, cereal box move bowl, cereal box pour bowl,
           cereal box locate cereal box, cereal box release cereal box]
time_limit: 200
